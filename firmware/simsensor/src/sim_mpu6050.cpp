#include "boomsense/firmware/sim_mpu6050.hpp"

#include "boomsense/firmware/mpu6050_registers.hpp"

namespace boomsense::firmware {
namespace {

constexpr float kGravity_mps2 = 9.81f;  // INTERFACES.md section 1
constexpr float kRadToDeg = 57.29577951f;

int16_t to_raw(float value) noexcept {
  const float rounded = value >= 0.0f ? value + 0.5f : value - 0.5f;
  if (rounded >= 32767.0f) return 32767;  // the ADC saturates at full scale
  if (rounded <= -32768.0f) return -32768;
  return static_cast<int16_t>(rounded);
}

}  // namespace

SimMpu6050::SimMpu6050(MotionSource& motion, int16_t offset_x, int16_t offset_y, int16_t offset_z,
                       const SimMpuNoise& noise) noexcept
    : motion_(motion), noise_(noise), normal_(noise.seed), offsets_{offset_x, offset_y, offset_z} {
  reset();
}

void SimMpu6050::reset() noexcept {
  for (uint8_t& r : regs_) r = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const uint16_t word = static_cast<uint16_t>(offsets_[axis]);
    regs_[mpu6050::kXaOffsH + 2 * axis] = static_cast<uint8_t>(word >> 8);
    regs_[mpu6050::kXaOffsH + 2 * axis + 1] = static_cast<uint8_t>(word & 0xFFu);
  }
  regs_[mpu6050::kPwrMgmt1] = mpu6050::kPwrMgmt1Reset;
  regs_[mpu6050::kWhoAmI] = who_am_i_;
  pointer_ = 0;
  running_ = false;
}

bool SimMpu6050::asleep() const noexcept { return (regs_[mpu6050::kPwrMgmt1] & mpu6050::kSleepBit) != 0; }

uint32_t SimMpu6050::sample_period_us() const noexcept {
  // Register map section 4.2: gyroscope output rate 8 kHz with DLPF_CFG 0
  // or 7, else 1 kHz; sample rate = output rate / (1 + SMPLRT_DIV).
  const uint8_t dlpf = regs_[mpu6050::kConfig] & 0x07u;
  const uint32_t base_period_us = (dlpf == 0 || dlpf == 7) ? 125u : 1000u;
  return base_period_us * (1u + regs_[mpu6050::kSmplrtDiv]);
}

void SimMpu6050::advance_to(uint64_t t_us) noexcept {
  if (!running_) return;
  const uint32_t period_us = sample_period_us();
  if (needs_phase_) {
    // Woken up: the first sample is ready one period after the first look.
    needs_phase_ = false;
    next_sample_us_ = t_us + period_us;
    return;
  }
  if (next_sample_us_ > t_us) return;
  // Only the newest due sample is visible in the registers; older ones were
  // overwritten, so only it is computed (after a long gap as well).
  const uint64_t missed = (t_us - next_sample_us_) / period_us;
  const uint64_t tick_us = next_sample_us_ + missed * period_us;
  samples_generated_ += static_cast<uint32_t>(missed + 1);
  generate(tick_us);
  next_sample_us_ = tick_us + period_us;
}

void SimMpu6050::generate(uint64_t t_us) noexcept {
  MotionSample m = motion_.sample(t_us);
  for (int axis = 0; axis < 3; ++axis) {
    m.specific_force_mps2[axis] += noise_.accel_sigma_mps2 * normal_.normal();
    m.angular_rate_radps[axis] += noise_.gyro_sigma_radps * normal_.normal();
  }
  m.temperature_degC += noise_.temp_sigma_degC * normal_.normal();
  const uint8_t afs = (regs_[mpu6050::kAccelConfig] >> 3) & 0x03u;
  const uint8_t fs = (regs_[mpu6050::kGyroConfig] >> 3) & 0x03u;
  const float accel_lsb_per_mps2 = static_cast<float>(16384 >> afs) / kGravity_mps2;
  const float gyro_lsb_per_radps = 131.0f / static_cast<float>(1 << fs) * kRadToDeg;
  for (int axis = 0; axis < 3; ++axis) {
    store_word(static_cast<uint8_t>(mpu6050::kAccelXoutH + 2 * axis),
               to_raw(m.specific_force_mps2[axis] * accel_lsb_per_mps2));
    store_word(static_cast<uint8_t>(mpu6050::kAccelXoutH + 8 + 2 * axis),
               to_raw(m.angular_rate_radps[axis] * gyro_lsb_per_radps));
  }
  // Register map section 4.18: T_degC = TEMP_OUT / 340 + 36.53.
  store_word(mpu6050::kAccelXoutH + 6, to_raw((m.temperature_degC - 36.53f) * 340.0f));
  regs_[mpu6050::kIntStatus] |= mpu6050::kDataRdyBit;
}

void SimMpu6050::store_word(uint8_t address, int16_t value) noexcept {
  const uint16_t word = static_cast<uint16_t>(value);
  regs_[address] = static_cast<uint8_t>(word >> 8);
  regs_[address + 1] = static_cast<uint8_t>(word & 0xFFu);
}

void SimMpu6050::write(const uint8_t* data, size_t size) noexcept {
  if (size == 0) return;
  pointer_ = data[0] & 0x7Fu;
  for (size_t i = 1; i < size; ++i) {
    const uint8_t address = pointer_;
    pointer_ = static_cast<uint8_t>((pointer_ + 1) & 0x7Fu);
    const bool read_only = (address >= mpu6050::kAccelXoutH && address < mpu6050::kAccelXoutH + mpu6050::kBurstSize) ||
                           address == mpu6050::kWhoAmI || address == mpu6050::kIntStatus;
    if (read_only) continue;
    if (address == mpu6050::kPwrMgmt1 && (data[i] & mpu6050::kDeviceResetBit) != 0) {
      reset();
      return;
    }
    regs_[address] = data[i];
    if (address == mpu6050::kPwrMgmt1) {
      const bool was_running = running_;
      running_ = !asleep();
      if (running_ && !was_running) needs_phase_ = true;
    }
  }
}

void SimMpu6050::read(uint8_t* out, size_t size) noexcept {
  for (size_t i = 0; i < size; ++i) {
    out[i] = regs_[pointer_];
    if (pointer_ == mpu6050::kIntStatus) regs_[mpu6050::kIntStatus] = 0;  // cleared on read
    pointer_ = static_cast<uint8_t>((pointer_ + 1) & 0x7Fu);
  }
}

uint32_t SimI2cBus::bits_to_us(uint32_t bits) const noexcept {
  return static_cast<uint32_t>((static_cast<uint64_t>(bits) * 1'000'000u + settings_.clock_hz - 1) /
                               settings_.clock_hz);
}

I2cStatus SimI2cBus::write_read(uint8_t address, const uint8_t* tx, size_t tx_size, uint8_t* rx, size_t rx_size,
                                uint32_t timeout_us) noexcept {
  ++transactions_;
  if (sda_stuck_) {
    // The master waits for the bus to become idle until its timeout.
    ++timeouts_;
    time_.spend_us(timeout_us);
    return I2cStatus::kBusStuck;
  }
  if (hang_) {
    ++timeouts_;
    time_.spend_us(timeout_us);
    return I2cStatus::kTimeout;
  }
  if (missing_ || address != address_) {
    time_.spend_us(settings_.overhead_us + bits_to_us(1 + 9 + 1));  // start, address, NACK, stop
    return I2cStatus::kNack;
  }
  if (nacks_pending_ > 0) {
    --nacks_pending_;
    time_.spend_us(settings_.overhead_us + bits_to_us(1 + 9 + 1));
    return I2cStatus::kNack;
  }
  // Write phase: start + address + bytes; read phase: repeated start +
  // address + bytes; stop.
  uint32_t bits = 1 + 9 * static_cast<uint32_t>(1 + tx_size) + 1;
  if (rx_size > 0) bits += 1 + 9 * static_cast<uint32_t>(1 + rx_size);
  time_.spend_us(settings_.overhead_us + bits_to_us(bits));
  // The registers are sampled at the end of the transaction's time.
  device_.advance_to(time_.sim_now_us());
  device_.write(tx, tx_size);
  if (rx_size > 0) device_.read(rx, rx_size);
  return I2cStatus::kOk;
}

bool SimI2cBus::recover() noexcept {
  ++recoveries_;
  time_.spend_us(bits_to_us(9 + 2));  // nine SCL pulses and a STOP
  if (sda_stuck_ && stuck_released_by_recovery_) sda_stuck_ = false;
  return !sda_stuck_;
}

}  // namespace boomsense::firmware
