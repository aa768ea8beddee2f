// Register-level simulated MPU-6050 and a simulated I2C bus with fault
// injection. Freestanding: linked into the host virtual package, the unit
// tests and the QEMU image alike.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "boomsense/firmware/hal.hpp"
#include "boomsense/firmware/motion_source.hpp"

namespace boomsense::firmware {

// Time as the simulation sees it: the bus spends time on every transaction
// (host: advances a virtual clock; QEMU: waits on SysTick).
class SimTimebase {
 public:
  virtual uint64_t sim_now_us() noexcept = 0;
  virtual void spend_us(uint32_t us) noexcept = 0;

 protected:
  ~SimTimebase() = default;
};

// A virtual clock: both the firmware's microsecond clock and the simulation's
// timebase. Starts at `start_us` (tests start near 2^32 to cross the wrap).
class SimClock final : public SimTimebase, public MicrosClock {
 public:
  explicit SimClock(uint64_t start_us = 0) noexcept : t_us_(start_us) {}
  uint64_t sim_now_us() noexcept override { return t_us_; }
  void spend_us(uint32_t us) noexcept override { t_us_ += us; }
  uint32_t now_us() noexcept override { return static_cast<uint32_t>(t_us_); }
  void advance_us(uint64_t us) noexcept { t_us_ += us; }

 private:
  uint64_t t_us_;
};

// The sensor's own white noise, added to the motion's truth before
// quantisation (a real MPU-6050 never repeats a reading exactly, which the
// firmware's compare-and-drop relies on). Defaults from the data sheet's
// noise densities (accelerometer 400 ug/sqrt(Hz), gyroscope
// 0.005 deg/s/sqrt(Hz)) over the 184/188 Hz bandwidth.
struct SimMpuNoise {
  float accel_sigma_mps2 = 0.053f;
  float gyro_sigma_radps = 0.0012f;
  float temp_sigma_degC = 0.01f;
  uint32_t seed = 1;
};

class SimMpu6050 {
 public:
  SimMpu6050(MotionSource& motion, int16_t offset_x, int16_t offset_y, int16_t offset_z,
             const SimMpuNoise& noise = {}) noexcept;

  // Power-on or DEVICE_RESET: registers to their reset values, asleep. The
  // factory offsets (OTP) survive.
  void reset() noexcept;
  // Produces every sample due up to t_us (at the configured output rate,
  // only while awake).
  void advance_to(uint64_t t_us) noexcept;
  // An I2C write: first byte sets the register pointer, the rest are written
  // with auto-increment.
  void write(const uint8_t* data, size_t size) noexcept;
  // An I2C read from the register pointer, auto-incrementing.
  void read(uint8_t* out, size_t size) noexcept;

  uint8_t reg(uint8_t address) const noexcept { return regs_[address & 0x7Fu]; }
  // Another part on the board (MPU-6500 answers 0x70, MPU-9250 0x71).
  void set_who_am_i(uint8_t value) noexcept {
    who_am_i_ = value;
    regs_[0x75] = value;
  }
  uint32_t samples_generated() const noexcept { return samples_generated_; }
  uint32_t sample_period_us() const noexcept;
  bool asleep() const noexcept;

 private:
  void generate(uint64_t t_us) noexcept;
  void store_word(uint8_t address, int16_t value) noexcept;

  MotionSource& motion_;
  SimMpuNoise noise_;
  NormalSource normal_;
  int16_t offsets_[3];
  uint8_t regs_[128] = {};
  uint8_t pointer_ = 0;
  uint8_t who_am_i_ = 0x68;
  bool running_ = false;      // awake and producing
  bool needs_phase_ = false;  // just woken: sample phase starts at the next advance
  uint64_t next_sample_us_ = 0;
  uint32_t samples_generated_ = 0;
};

struct SimBusSettings {
  uint32_t clock_hz = 400'000;  // Fast-mode I2C
  uint32_t overhead_us = 0;     // software cost per transaction
};

// One simulated MPU-6050 on a simulated bus. Time per transaction is the
// I2C bit count (9 bits a byte, start, repeated start, stop) at clock_hz.
class SimI2cBus final : public I2cBus {
 public:
  SimI2cBus(SimTimebase& time, SimMpu6050& device, uint8_t address, const SimBusSettings& settings = {}) noexcept
      : time_(time), device_(device), address_(address), settings_(settings) {}

  I2cStatus write_read(uint8_t address, const uint8_t* tx, size_t tx_size, uint8_t* rx, size_t rx_size,
                       uint32_t timeout_us) noexcept override;
  bool recover() noexcept override;

  // Fault injection.
  void set_missing(bool missing) noexcept { missing_ = missing; }       // no ACK on the address
  void nack_next(uint32_t count) noexcept { nacks_pending_ = count; }   // NACK the next transactions
  void set_sda_stuck(bool stuck, bool released_by_recovery) noexcept {  // SDA held low
    sda_stuck_ = stuck;
    stuck_released_by_recovery_ = released_by_recovery;
  }
  void set_hang(bool hang) noexcept { hang_ = hang; }  // SCL stretched forever: every transaction times out

  uint32_t transactions() const noexcept { return transactions_; }
  uint32_t recoveries() const noexcept { return recoveries_; }
  uint32_t timeouts() const noexcept { return timeouts_; }

 private:
  uint32_t bits_to_us(uint32_t bits) const noexcept;

  SimTimebase& time_;
  SimMpu6050& device_;
  uint8_t address_;
  SimBusSettings settings_;
  bool missing_ = false;
  uint32_t nacks_pending_ = 0;
  bool sda_stuck_ = false;
  bool stuck_released_by_recovery_ = true;
  bool hang_ = false;
  uint32_t transactions_ = 0;
  uint32_t recoveries_ = 0;
  uint32_t timeouts_ = 0;
};

}  // namespace boomsense::firmware
