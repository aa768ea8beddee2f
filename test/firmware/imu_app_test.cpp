// The firmware core against the simulated MPU-6050, with faults injected.
#include <gtest/gtest.h>

#include <string>

#include "boomsense/firmware/mpu6050_registers.hpp"
#include "boomsense/firmware/version.hpp"
#include "sim_board.hpp"

namespace boomsense::firmware {
namespace {

using testing::decode_all;
using testing::SimBoard;

size_t count_of(const std::string& haystack, const std::string& needle) {
  size_t n = 0;
  for (size_t pos = haystack.find(needle); pos != std::string::npos; pos = haystack.find(needle, pos + 1)) ++n;
  return n;
}

TEST(SerialNumber, GivenFactoryOffsetsThenFollowsEquation1ModuloTwoTo24) {
  // Ns = 2^16 oX + 2^8 oY + oZ (design document eq. 1), low 24 bits.
  EXPECT_EQ(serial_from_offsets(0x12, 0x34, 0x56), 0x123456u);
  EXPECT_EQ(serial_from_offsets(1, 0, 0), 0x010000u);
  const int64_t ns = 65536LL * -1234 + 256LL * 567 + 1502;
  EXPECT_EQ(serial_from_offsets(-1234, 567, 1502), static_cast<uint32_t>(static_cast<uint64_t>(ns) & 0xFFFFFFu));
  EXPECT_LE(serial_from_offsets(-32768, -32768, -32768), 0xFFFFFFu);
}

TEST(ImuApp, GivenHealthySensorWhenRunOneSecondThenSendsValidFramesAtOneKilohertz) {
  SimBoard board;
  board.run_for(1'000'000);
  ASSERT_EQ(board.app.state(), AppState::kRunning);
  const auto frames = decode_all(board.serial.bytes);
  EXPECT_NEAR(static_cast<double>(frames.size()), 1000.0, 5.0);
  const uint32_t expected_serial = serial_from_offsets(SimBoard::kOffsetX, SimBoard::kOffsetY, SimBoard::kOffsetZ);
  EXPECT_EQ(board.app.serial_number(), expected_serial);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].serial, expected_serial);
    // Still and level at +-8 g: az about 4096 LSB, gyro near zero.
    EXPECT_NEAR(frames[i].accel_raw[2], 4096, 150);  // noise sd about 25 LSB
    EXPECT_NEAR(frames[i].gyro_raw[0], 0, 40);
    if (i > 0) {
      const uint32_t dt_us = frames[i].device_us - frames[i - 1].device_us;
      EXPECT_GE(dt_us, 600u);
      EXPECT_LE(dt_us, 1400u);
    }
  }
  // Polled as fast as the 400 kHz bus allows: every 1 ms sample is read
  // about 2.5 times, the unchanged readings dropped.
  EXPECT_GE(board.app.stats().sample_reads, 2400u);
  EXPECT_GE(board.app.stats().duplicates, 1300u);
  EXPECT_EQ(board.app.stats().frames_sent, frames.size());
}

TEST(ImuApp, GivenOneMegahertzBusThenPollsAtLeast2700TimesASecond) {
  SimBoard board(1'000, {}, SimBusSettings{1'000'000, 0});
  board.run_for(1'000'000);
  EXPECT_GE(board.app.stats().sample_reads, 2700u);
}

TEST(ImuApp, WhenInitialisedThenSensorConfiguredForRangesFilterAndRate) {
  SimBoard board;
  board.run_for(10'000);
  EXPECT_EQ(board.mpu.reg(mpu6050::kPwrMgmt1), 0x01);     // awake, PLL on X gyro
  EXPECT_EQ(board.mpu.reg(mpu6050::kGyroConfig), 0x08);   // +-500 deg/s
  EXPECT_EQ(board.mpu.reg(mpu6050::kAccelConfig), 0x10);  // +-8 g
  EXPECT_EQ(board.mpu.reg(mpu6050::kConfig), 0x01);       // DLPF 184/188 Hz
  EXPECT_EQ(board.mpu.reg(mpu6050::kSmplrtDiv), 0x00);
  EXPECT_EQ(board.mpu.sample_period_us(), 1000u);
  EXPECT_NE(board.serial.text().find("boomsense-imu: ok serial "), std::string::npos);
}

TEST(ImuApp, WhenInitialisedThenOkLineNamesSerialAndFirmwareVersionOnce) {
  SimBoard board;
  board.run_for(100'000);
  const std::string ok = "boomsense-imu: ok serial " + std::to_string(board.app.serial_number()) + " version " +
                         firmware_version() + "\n";
  EXPECT_EQ(count_of(board.serial.text(), ok), 1u) << board.serial.text().substr(0, 200);
  EXPECT_STRNE(firmware_version(), "");
  EXPECT_EQ(std::string(firmware_version()).find(' '), std::string::npos);
}

TEST(ImuApp, GivenVersionSettingThenOkLineReportsIt) {
  ImuAppSettings settings;
  settings.version = "9.8.7-test";
  SimBoard board(1'000, settings);
  board.run_for(10'000);
  EXPECT_NE(board.serial.text().find(" version 9.8.7-test\n"), std::string::npos);
}

TEST(ImuApp, WhenAnnouncedWhileRunningThenOkLineSentAgainOnceAtTheNextStep) {
  SimBoard board;
  board.run_for(50'000);
  ASSERT_EQ(board.app.state(), AppState::kRunning);
  EXPECT_EQ(count_of(board.serial.text(), "boomsense-imu: ok serial "), 1u);
  board.app.announce();
  board.app.step();
  EXPECT_EQ(count_of(board.serial.text(), "boomsense-imu: ok serial "), 2u);
  board.run_for(50'000);
  EXPECT_EQ(count_of(board.serial.text(), "boomsense-imu: ok serial "), 2u);  // once per announce
  // The frames around the line still decode, none lost to it.
  EXPECT_GE(decode_all(board.serial.bytes).size(), 95u);
}

TEST(ImuApp, WhenAnnouncedInFaultThenOnlyTheOkLineOfTheRecoveryIsSent) {
  SimBoard board;
  board.bus.set_missing(true);
  board.run_for(100'000);
  ASSERT_EQ(board.app.state(), AppState::kFault);
  board.app.announce();
  board.run_for(100'000);
  EXPECT_EQ(count_of(board.serial.text(), "boomsense-imu: ok serial "), 0u);
  board.bus.set_missing(false);
  board.run_for(3'000'000);
  ASSERT_EQ(board.app.state(), AppState::kRunning);
  EXPECT_EQ(count_of(board.serial.text(), "boomsense-imu: ok serial "), 1u);
}

TEST(ImuApp, GivenMissingSensorThenLoopNeverHangsAndRetriesWithBackOff) {
  SimBoard board;
  board.bus.set_missing(true);
  const uint64_t longest_step_us = board.run_for(10'000'000);
  EXPECT_EQ(board.app.state(), AppState::kFault);
  EXPECT_EQ(board.app.last_fault(), SensorError::kNack);
  EXPECT_LT(longest_step_us, 3'000u);  // one bus timeout at most
  EXPECT_TRUE(decode_all(board.serial.bytes).empty());
  // 50 ms doubling to 2 s: 0.05+0.1+0.2+0.4+0.8+1.6 s then every 2 s: about 9 attempts in 10 s.
  EXPECT_GE(board.app.stats().init_attempts, 8u);
  EXPECT_LE(board.app.stats().init_attempts, 11u);
  EXPECT_EQ(board.app.current_retry_delay_us(), 2'000'000u);
  const std::string text = board.serial.text();
  EXPECT_NE(text.find("boomsense-imu: fault no-ack attempt 1 retry-in-ms 50\n"), std::string::npos);
  EXPECT_NE(text.find("boomsense-imu: fault no-ack attempt 3 retry-in-ms 200\n"), std::string::npos);
  EXPECT_EQ(text.find('\r'), std::string::npos);  // never the frame delimiter
  EXPECT_GT(board.watchdog.kicks, 100'000u);

  // WHEN the sensor is plugged in THEN the next retry brings frames.
  board.bus.set_missing(false);
  board.run_for(2'500'000);
  EXPECT_EQ(board.app.state(), AppState::kRunning);
  EXPECT_GT(decode_all(board.serial.bytes).size(), 400u);
}

TEST(ImuApp, GivenNackMidRunThenFaultsAndResumesWithinAFewRetries) {
  SimBoard board;
  board.run_for(200'000);
  const size_t before = decode_all(board.serial.bytes).size();
  board.bus.nack_next(2);  // the failing read and the first retry's WHO_AM_I
  board.run_for(1'000);
  EXPECT_EQ(board.app.state(), AppState::kFault);
  EXPECT_EQ(board.app.last_fault(), SensorError::kNack);
  board.run_for(300'000);
  EXPECT_EQ(board.app.state(), AppState::kRunning);
  EXPECT_EQ(board.app.stats().faults, 1u);
  const size_t after = decode_all(board.serial.bytes).size();
  EXPECT_GT(after - before, 100u);
  EXPECT_EQ(count_of(board.serial.text(), "boomsense-imu: fault no-ack"), 2u);
}

TEST(ImuApp, GivenSdaHeldLowThenRecoversBusByClockingScl) {
  SimBoard board;
  board.run_for(100'000);
  board.bus.set_sda_stuck(true, /*released_by_recovery=*/true);
  board.run_for(200'000);
  EXPECT_EQ(board.app.state(), AppState::kRunning);
  EXPECT_GE(board.bus.recoveries(), 1u);
  EXPECT_NE(board.serial.text().find("boomsense-imu: fault bus-stuck attempt 1"), std::string::npos);
}

TEST(ImuApp, GivenSdaShortedLowThenStaysInFaultBlinksThreeAndNeverHangs) {
  SimBoard board;
  board.run_for(100'000);
  board.bus.set_sda_stuck(true, /*released_by_recovery=*/false);
  const uint64_t longest_step_us = board.run_for(5'000'000);
  EXPECT_EQ(board.app.state(), AppState::kFault);
  EXPECT_EQ(board.app.last_fault(), SensorError::kBusStuck);
  EXPECT_LT(longest_step_us, 3'000u);
  EXPECT_EQ(fault_blink_count(SensorError::kBusStuck), 3);
}

TEST(ImuApp, GivenClockStretchedForeverThenEveryTransactionTimesOut) {
  SimBoard board;
  board.run_for(100'000);
  board.bus.set_hang(true);
  const uint64_t longest_step_us = board.run_for(1'000'000);
  EXPECT_EQ(board.app.last_fault(), SensorError::kTimeout);
  EXPECT_LE(longest_step_us, 2'000u + 100u);  // one timeout plus the recovery pulses
  board.bus.set_hang(false);
  board.run_for(1'000'000);
  EXPECT_EQ(board.app.state(), AppState::kRunning);
}

TEST(ImuApp, GivenSensorResetMidRunThenDetectsReinitialisesAndSendsNoZeroFrame) {
  SimBoard board;
  board.run_for(300'000);
  const size_t before = decode_all(board.serial.bytes).size();
  board.mpu.reset();  // brown-out: registers to reset values, asleep
  board.run_for(30'000);
  EXPECT_EQ(board.app.last_fault(), SensorError::kConfigLost);
  board.run_for(200'000);
  EXPECT_EQ(board.app.state(), AppState::kRunning);
  EXPECT_EQ(board.mpu.reg(mpu6050::kAccelConfig), 0x10);
  const auto frames = decode_all(board.serial.bytes);
  EXPECT_GT(frames.size() - before, 100u);
  for (const auto& f : frames) EXPECT_NE(f.accel_raw[2], 0);
  EXPECT_NE(board.serial.text().find("boomsense-imu: fault sensor-reset attempt 1"), std::string::npos);
}

TEST(ImuApp, GivenMicrosecondCounterWrapsThenFramesContinue) {
  SimBoard board(0xFFFFFFFFull - 300'000);
  board.run_for(600'000);
  const auto frames = decode_all(board.serial.bytes);
  EXPECT_NEAR(static_cast<double>(frames.size()), 600.0, 5.0);
  bool wrapped = false;
  for (size_t i = 1; i < frames.size(); ++i) {
    if (frames[i].device_us < frames[i - 1].device_us) wrapped = true;
    EXPECT_LE(frames[i].device_us - frames[i - 1].device_us, 1400u);
  }
  EXPECT_TRUE(wrapped);
}

TEST(ImuApp, GivenHostNotReadingThenFramesDroppedAndLoopContinues) {
  SimBoard board;
  board.serial.set_room(false);
  board.run_for(100'000);
  EXPECT_EQ(board.app.state(), AppState::kRunning);
  EXPECT_GT(board.app.stats().frames_dropped, 90u);
  board.serial.set_room(true);
  board.run_for(100'000);
  EXPECT_GT(decode_all(board.serial.bytes).size(), 90u);
}

TEST(ImuApp, GivenDataReadyStatusTriggerThenOneBurstReadPerSample) {
  ImuAppSettings settings;
  settings.use_trigger(SampleTrigger::kDataReadyStatus);
  SimBoard board(1'000, settings);
  board.run_for(1'000'000);
  const auto frames = decode_all(board.serial.bytes);
  EXPECT_NEAR(static_cast<double>(frames.size()), 1000.0, 5.0);
  EXPECT_LE(board.app.stats().sample_reads, frames.size() + 2);
  EXPECT_EQ(board.mpu.reg(mpu6050::kIntEnable), 0x01);
}

TEST(ImuApp, GivenExternalSyncOptionThenFsyncLatchedIntoTemperatureLsb) {
  ImuAppSettings settings;
  settings.sensor.external_sync = true;
  SimBoard board(1'000, settings);
  board.run_for(10'000);
  EXPECT_EQ(board.mpu.reg(mpu6050::kConfig), 0x09);  // EXT_SYNC_SET = 1, DLPF 1
  EXPECT_EQ(board.app.state(), AppState::kRunning);
}

TEST(ImuApp, GivenAnotherPartAnswersThenWrongWhoAmIFaultAndFourFlashes) {
  SimBoard board;
  board.mpu.set_who_am_i(0x70);  // an MPU-6500
  board.run_for(500'000);
  EXPECT_EQ(board.app.state(), AppState::kFault);
  EXPECT_EQ(board.app.last_fault(), SensorError::kWrongWhoAmI);
  EXPECT_EQ(fault_blink_count(SensorError::kWrongWhoAmI), 4);
  EXPECT_NE(board.serial.text().find("boomsense-imu: fault wrong-who-am-i attempt 1"), std::string::npos);
  EXPECT_NE(board.mpu.reg(mpu6050::kPwrMgmt1), 0x01);  // never configured
}

// The INT pin's interrupt, as the Teensy adapter latches it: set when the
// sensor produced a sample.
class SimDataReadyPin final : public DataReadyPin {
 public:
  explicit SimDataReadyPin(SimMpu6050& mpu) : mpu_(mpu) {}
  bool take() noexcept override {
    const uint32_t n = mpu_.samples_generated();
    const bool ready = n != seen_;
    seen_ = n;
    return ready;
  }

 private:
  SimMpu6050& mpu_;
  uint32_t seen_ = 0;
};

TEST(ImuApp, GivenDataReadyPinTriggerThenReadsOnlyWhenTheInterruptFired) {
  SimClock clock(1'000);
  NoiseMotion motion(5);
  SimMpu6050 mpu(motion, 1, 2, 3);
  SimI2cBus bus(clock, mpu, 0x68);
  testing::CaptureSerial serial;
  testing::FakeLed led;
  testing::FakeWatchdog watchdog;
  SimDataReadyPin pin(mpu);
  ImuAppSettings settings;
  settings.use_trigger(SampleTrigger::kDataReadyPin);
  ImuApp app(bus, serial, clock, led, watchdog, settings, &pin);
  // The pin only changes when the bus runs (the simulation advances then),
  // so let time pass through the periodic checks and a poll of the clock.
  const uint64_t end = clock.sim_now_us() + 1'000'000;
  while (clock.sim_now_us() < end) {
    app.step();
    clock.advance_us(20);
    mpu.advance_to(clock.sim_now_us());  // the sensor runs on its own clock
  }
  const auto frames = decode_all(serial.bytes);
  EXPECT_NEAR(static_cast<double>(frames.size()), 1000.0, 5.0);
  EXPECT_LE(app.stats().sample_reads, frames.size() + 2);
  EXPECT_EQ(app.stats().duplicates, 0u);
}

TEST(ImuApp, GivenPinTriggerButNoPinThenFallsBackToPollAndCompare) {
  ImuAppSettings settings;
  settings.trigger = SampleTrigger::kDataReadyPin;
  SimBoard board(1'000, settings);
  board.run_for(1'000'000);
  EXPECT_NEAR(static_cast<double>(decode_all(board.serial.bytes).size()), 1000.0, 5.0);
  EXPECT_GT(board.app.stats().duplicates, 1000u);
}

TEST(Led, WhenRunningThenBlinksOnceASecond) {
  SimBoard board;
  board.run_for(10'000);
  const int changes_before = board.led.changes;
  board.run_for(5'000'000);
  EXPECT_NEAR(board.led.changes - changes_before, 10, 1);  // 2 changes a second
}

TEST(Led, InFaultThenShowsCodeAsShortFlashesEveryTwoSeconds) {
  // Two flashes: on 0-150 ms, off, on 300-450 ms, then dark to 2 s.
  EXPECT_TRUE(fault_led_on(2, 0));
  EXPECT_FALSE(fault_led_on(2, 200'000));
  EXPECT_TRUE(fault_led_on(2, 400'000));
  EXPECT_FALSE(fault_led_on(2, 700'000));
  EXPECT_FALSE(fault_led_on(2, 1'900'000));
  EXPECT_TRUE(fault_led_on(2, 2'000'000));
  SimBoard board;
  board.bus.set_missing(true);
  board.run_for(4'000'000);
  // one flash per 2 s period (no-ack) = 2 changes a period
  EXPECT_NEAR(board.led.changes, 4, 2);
}

}  // namespace
}  // namespace boomsense::firmware
