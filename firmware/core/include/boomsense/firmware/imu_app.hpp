// The IMU package main loop (design document section 3.3.1), as a state
// machine stepped by the board's loop: it never blocks and never waits, so a
// missing, stuck or reset sensor costs at most one bus timeout per step.
//
//   starting -> running            sensor initialised, frames flow
//   running  -> fault              a transaction failed, or the sensor lost
//                                  its configuration (reset mid-run)
//   fault    -> running            a retry succeeded (bus recovery first,
//                                  retries back off exponentially)
//
// Fault report (docs/firmware.md): while in fault no frame is sent; each
// failed attempt sends one ASCII line "boomsense-imu: fault <name> attempt <n>
// retry-in-ms <ms>\n", a successful initialisation "boomsense-imu: ok serial
// <decimal> version <firmware version>\n". The lines never contain 0x0D, the frame delimiter, so frame
// decoders skip them. The LED blinks <code> short flashes every 2 s in fault,
// and changes state every 0.5 s (one blink a second) while running.
#pragma once

#include <stdint.h>

#include "boomsense/firmware/hal.hpp"
#include "boomsense/firmware/mpu6050.hpp"

namespace boomsense::firmware {

enum class SampleTrigger : uint8_t {
  kPollCompare,      // read as fast as the bus allows, drop unchanged readings (the original)
  kDataReadyStatus,  // poll INT_STATUS (1 byte) and burst-read only new samples
  kDataReadyPin,     // burst-read when the INT pin's interrupt fired (DataReadyPin)
};

enum class AppState : uint8_t { kStarting, kRunning, kFault };

struct ImuAppSettings {
  Mpu6050Settings sensor;
  SampleTrigger trigger = SampleTrigger::kPollCompare;
  uint32_t retry_initial_us = 50'000;  // first retry 50 ms after a fault
  uint32_t retry_max_us = 2'000'000;   // doubling back-off capped at 2 s
  uint32_t stale_timeout_us = 20'000;  // no new sample for 20 periods: check the sensor
  uint32_t config_check_period_us = 1'000'000;
  // The version the ok line reports; nullptr: this build's own
  // (firmware_version()). The virtual package on the flasher's test bench
  // reports the version found in the emulated flash instead.
  const char* version = nullptr;

  // The trigger with what it needs of the sensor: either data-ready trigger
  // needs the MPU-6050's data-ready interrupt (INT_ENABLE DATA_RDY_EN: the
  // INT_STATUS bit and the INT pin), poll-and-compare none.
  constexpr void use_trigger(SampleTrigger t) {
    trigger = t;
    sensor.data_ready_interrupt = t != SampleTrigger::kPollCompare;
  }
};

struct ImuAppStats {
  uint32_t steps = 0;
  uint32_t sample_reads = 0;  // 14-byte burst reads
  uint32_t duplicates = 0;    // unchanged readings discarded
  uint32_t frames_sent = 0;
  uint32_t frames_dropped = 0;  // serial line had no room
  uint32_t faults = 0;
  uint32_t init_attempts = 0;
  uint32_t bus_recoveries = 0;
};

// LED code of a fault: the number of short flashes.
uint8_t fault_blink_count(SensorError error) noexcept;
// LED state in fault, `t_us` after entering it: `count` flashes of 150 ms
// on / 150 ms off, then dark until the 2 s period ends.
bool fault_led_on(uint8_t count, uint32_t t_us) noexcept;

class ImuApp {
 public:
  ImuApp(I2cBus& bus, SerialOut& serial, MicrosClock& clock, Led& led, Watchdog& watchdog,
         const ImuAppSettings& settings, DataReadyPin* data_ready = nullptr) noexcept;

  // One loop iteration.
  void step() noexcept;
  // Sends the ok line again (serial and version) at the next step while
  // running: the board calls it when a host opens the port, which may have
  // missed the line sent at start-up.
  void announce() noexcept { announce_ = true; }

  AppState state() const noexcept { return state_; }
  SensorError last_fault() const noexcept { return last_fault_; }
  uint32_t serial_number() const noexcept { return serial_; }
  const ImuAppStats& stats() const noexcept { return stats_; }
  uint32_t current_retry_delay_us() const noexcept { return retry_delay_us_; }
  bool led_on() const noexcept { return led_on_; }

 private:
  void attempt_init(uint32_t now_us) noexcept;
  void enter_fault(SensorError error, uint32_t now_us) noexcept;
  void run(uint32_t now_us) noexcept;
  void check_sensor(uint32_t now_us) noexcept;
  void send_sample(const RawSample& sample) noexcept;
  void update_led(uint32_t now_us) noexcept;
  void send_fault_line(uint32_t attempt) noexcept;
  void send_ok_line() noexcept;

  I2cBus& bus_;
  SerialOut& serial_out_;
  MicrosClock& clock_;
  Led& led_;
  Watchdog& watchdog_;
  DataReadyPin* data_ready_;
  ImuAppSettings settings_;
  Mpu6050 sensor_;

  AppState state_ = AppState::kStarting;
  SensorError last_fault_ = SensorError::kOk;
  uint32_t serial_ = 0;
  uint32_t attempts_in_fault_ = 0;
  uint32_t retry_delay_us_ = 0;
  uint32_t next_retry_us_ = 0;
  uint32_t fault_since_us_ = 0;
  uint32_t last_new_sample_us_ = 0;
  uint32_t last_check_us_ = 0;
  uint32_t last_led_toggle_us_ = 0;
  bool led_on_ = false;
  bool announce_ = false;
  bool have_previous_ = false;
  RawSample previous_;
  ImuAppStats stats_;
};

}  // namespace boomsense::firmware
