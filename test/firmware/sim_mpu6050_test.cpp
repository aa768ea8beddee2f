// The simulated MPU-6050 answers like the data sheet says.
#include <gtest/gtest.h>

#include <cmath>

#include "boomsense/firmware/mpu6050_registers.hpp"
#include "boomsense/firmware/sim_mpu6050.hpp"

namespace boomsense::firmware {
namespace {

class TiltedSpin final : public MotionSource {
 public:
  MotionSample sample(uint64_t) noexcept override {
    MotionSample s;
    s.specific_force_mps2[0] = 9.81f;    // 1 g on x
    s.specific_force_mps2[2] = -19.62f;  // -2 g on z
    s.angular_rate_radps[1] = 1.0f;      // 57.3 deg/s about y
    s.temperature_degC = 36.53f + 10.0f;
    return s;
  }
};

constexpr SimMpuNoise kNoiseless{0.0f, 0.0f, 0.0f, 1};

void write_reg(SimI2cBus& bus, uint8_t reg, uint8_t value) {
  const uint8_t tx[2] = {reg, value};
  ASSERT_EQ(bus.write_read(mpu6050::kAddress, tx, 2, nullptr, 0, 1000), I2cStatus::kOk);
}

int16_t read_word(SimI2cBus& bus, uint8_t reg) {
  uint8_t rx[2] = {};
  EXPECT_EQ(bus.write_read(mpu6050::kAddress, &reg, 1, rx, 2, 1000), I2cStatus::kOk);
  return static_cast<int16_t>(static_cast<uint16_t>((rx[0] << 8) | rx[1]));
}

// Out of sleep on the gyro's PLL, with the low-pass filter setting given.
void wake(SimI2cBus& bus, uint8_t config) {
  write_reg(bus, mpu6050::kPwrMgmt1, 0x01);
  write_reg(bus, mpu6050::kConfig, config);
}

// A noiseless part on its bus at t = 0, as most cases here start.
struct Rig {
  TiltedSpin motion;
  SimClock clock{0};
  SimMpu6050 mpu{motion, 1, 2, 3, kNoiseless};
  SimI2cBus bus{clock, mpu, mpu6050::kAddress};
};

TEST(SimMpu6050, GivenPowerOnThenAsleepAndAnswersWhoAmI) {
  TiltedSpin motion;
  SimMpu6050 mpu(motion, 1, 2, 3, kNoiseless);
  EXPECT_TRUE(mpu.asleep());
  EXPECT_EQ(mpu.reg(mpu6050::kWhoAmI), 0x68);
  EXPECT_EQ(mpu.reg(mpu6050::kPwrMgmt1), 0x40);
}

TEST(SimMpu6050, GivenRangeSettingsThenScalesMeasurementsAccordingly) {
  Rig rig;
  wake(rig.bus, 0x01);
  write_reg(rig.bus, mpu6050::kAccelConfig, mpu6050::kAccelFs8g);
  write_reg(rig.bus, mpu6050::kGyroConfig, mpu6050::kGyroFs500);
  rig.clock.advance_us(5'000);
  EXPECT_EQ(read_word(rig.bus, mpu6050::kAccelXoutH), 4096);
  EXPECT_EQ(read_word(rig.bus, mpu6050::kAccelXoutH + 4), -8192);
  EXPECT_NEAR(read_word(rig.bus, mpu6050::kAccelXoutH + 10), 3753, 1);  // 57.2958 * 65.5
  EXPECT_EQ(read_word(rig.bus, mpu6050::kAccelXoutH + 6), 3400);        // 10 degC * 340
  // +-2 g saturates -2 g at full scale... just below: -2 g * 16384 = -32768.
  write_reg(rig.bus, mpu6050::kAccelConfig, 0x00);
  rig.clock.advance_us(2'000);
  EXPECT_EQ(read_word(rig.bus, mpu6050::kAccelXoutH + 4), -32768);
  EXPECT_EQ(read_word(rig.bus, mpu6050::kAccelXoutH), 16384);
}

TEST(SimMpu6050, GivenDlpfDisabledThenSamplesAtEightKilohertz) {
  Rig rig;
  wake(rig.bus, 0x00);
  EXPECT_EQ(rig.mpu.sample_period_us(), 125u);
  write_reg(rig.bus, mpu6050::kConfig, 0x03);
  write_reg(rig.bus, mpu6050::kSmplrtDiv, 4);
  EXPECT_EQ(rig.mpu.sample_period_us(), 5000u);  // 1 kHz / 5
}

TEST(SimMpu6050, WhenIntStatusReadThenDataReadyCleared) {
  Rig rig;
  wake(rig.bus, 0x01);
  write_reg(rig.bus, mpu6050::kSmplrtDiv, 9);  // 100 Hz: no new sample between the two reads
  rig.clock.advance_us(3'000);
  uint8_t reg = mpu6050::kIntStatus;
  uint8_t status = 0;
  ASSERT_EQ(rig.bus.write_read(mpu6050::kAddress, &reg, 1, &status, 1, 1000), I2cStatus::kOk);
  EXPECT_EQ(status & 1, 1);
  ASSERT_EQ(rig.bus.write_read(mpu6050::kAddress, &reg, 1, &status, 1, 1000), I2cStatus::kOk);
  EXPECT_EQ(status & 1, 0);
}

TEST(SimI2cBus, GivenBurstReadAt400kHzThenTakesItsBitTime) {
  Rig rig;
  uint8_t reg = mpu6050::kAccelXoutH;
  uint8_t rx[14];
  ASSERT_EQ(rig.bus.write_read(mpu6050::kAddress, &reg, 1, rx, 14, 1000), I2cStatus::kOk);
  // start + 2 bytes + repeated start + 15 bytes + stop = 156 bits = 390 us.
  EXPECT_EQ(rig.clock.sim_now_us(), 390u);
}

TEST(SimMpu6050, GivenSensorNoiseThenStillReadingsNeverRepeatForLong) {
  StillMotion motion;
  SimClock clock(0);
  SimMpu6050 mpu(motion, 1, 2, 3);  // data-sheet noise
  SimI2cBus bus(clock, mpu, mpu6050::kAddress);
  wake(bus, 0x01);
  write_reg(bus, mpu6050::kAccelConfig, mpu6050::kAccelFs8g);
  int repeats = 0;
  int16_t previous = 0;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 1000; ++i) {
    clock.advance_us(1000);
    const int16_t az = read_word(bus, mpu6050::kAccelXoutH + 4);
    const int16_t gx = read_word(bus, mpu6050::kAccelXoutH + 8);
    if (i > 0 && az == previous && gx == 0) ++repeats;
    previous = az;
    sum += az;
    sum2 += static_cast<double>(az) * az;
  }
  EXPECT_LT(repeats, 20);
  const double mean = sum / 1000, sd = std::sqrt(sum2 / 1000 - mean * mean);
  EXPECT_NEAR(mean, 4096, 3);
  EXPECT_NEAR(sd, 0.053 / 9.81 * 4096, 5);  // about 22 LSB
}

TEST(SimI2cBus, GivenWrongAddressThenNack) {
  Rig rig;
  uint8_t reg = mpu6050::kWhoAmI;
  uint8_t rx = 0;
  EXPECT_EQ(rig.bus.write_read(0x69, &reg, 1, &rx, 1, 1000), I2cStatus::kNack);
}

}  // namespace
}  // namespace boomsense::firmware
