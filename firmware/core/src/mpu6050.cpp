#include "boomsense/firmware/mpu6050.hpp"

#include "boomsense/firmware/mpu6050_registers.hpp"

namespace boomsense::firmware {

const char* to_string(I2cStatus status) noexcept {
  switch (status) {
    case I2cStatus::kOk: return "ok";
    case I2cStatus::kNack: return "nack";
    case I2cStatus::kTimeout: return "timeout";
    case I2cStatus::kBusStuck: return "bus-stuck";
  }
  return "unknown";
}

const char* to_string(SensorError error) noexcept {
  switch (error) {
    case SensorError::kOk: return "ok";
    case SensorError::kNack: return "no-ack";
    case SensorError::kTimeout: return "timeout";
    case SensorError::kBusStuck: return "bus-stuck";
    case SensorError::kWrongWhoAmI: return "wrong-who-am-i";
    case SensorError::kConfigLost: return "sensor-reset";
  }
  return "unknown";
}

SensorError to_sensor_error(I2cStatus status) noexcept {
  switch (status) {
    case I2cStatus::kOk: return SensorError::kOk;
    case I2cStatus::kNack: return SensorError::kNack;
    case I2cStatus::kTimeout: return SensorError::kTimeout;
    case I2cStatus::kBusStuck: return SensorError::kBusStuck;
  }
  return SensorError::kTimeout;
}

SensorError Mpu6050::write_register(uint8_t reg, uint8_t value) noexcept {
  const uint8_t tx[2] = {reg, value};
  return to_sensor_error(bus_.write_read(settings_.address, tx, 2, nullptr, 0, settings_.timeout_us));
}

SensorError Mpu6050::read_registers(uint8_t reg, uint8_t* out, uint8_t count) noexcept {
  return to_sensor_error(bus_.write_read(settings_.address, &reg, 1, out, count, settings_.timeout_us));
}

uint8_t Mpu6050::expected_config() const noexcept {
  const uint8_t sync = settings_.external_sync ? mpu6050::kExtSyncTempOutL : 0;
  return static_cast<uint8_t>(sync | (settings_.dlpf_cfg & 0x07u));
}

SensorError Mpu6050::init() noexcept {
  uint8_t who = 0;
  if (const SensorError e = read_registers(mpu6050::kWhoAmI, &who, 1); e != SensorError::kOk) return e;
  if (who != mpu6050::kWhoAmIValue) return SensorError::kWrongWhoAmI;

  struct Write {
    uint8_t reg;
    uint8_t value;
  };
  const Write writes[] = {
      {mpu6050::kPwrMgmt1, mpu6050::kClkPllXGyro},  // wake, PLL on the X gyro (more stable clock)
      {mpu6050::kSmplrtDiv, settings_.smplrt_div},
      {mpu6050::kConfig, expected_config()},
      {mpu6050::kGyroConfig, mpu6050::kGyroFs500},
      {mpu6050::kAccelConfig, mpu6050::kAccelFs8g},
      // INT: active high, push-pull, 50 us pulse, cleared by reading INT_STATUS.
      {mpu6050::kIntPinCfg, 0x00},
      {mpu6050::kIntEnable, settings_.data_ready_interrupt ? mpu6050::kDataRdyBit : uint8_t{0}},
  };
  for (const Write& w : writes) {
    if (const SensorError e = write_register(w.reg, w.value); e != SensorError::kOk) return e;
  }
  return verify_config();
}

SensorError Mpu6050::verify_config() noexcept {
  uint8_t pwr = 0;
  if (const SensorError e = read_registers(mpu6050::kPwrMgmt1, &pwr, 1); e != SensorError::kOk) return e;
  uint8_t cfg[4] = {};  // SMPLRT_DIV, CONFIG, GYRO_CONFIG, ACCEL_CONFIG
  if (const SensorError e = read_registers(mpu6050::kSmplrtDiv, cfg, 4); e != SensorError::kOk) return e;
  const bool ok = pwr == mpu6050::kClkPllXGyro && cfg[0] == settings_.smplrt_div && cfg[1] == expected_config() &&
                  (cfg[2] & 0x18u) == mpu6050::kGyroFs500 && (cfg[3] & 0x18u) == mpu6050::kAccelFs8g;
  return ok ? SensorError::kOk : SensorError::kConfigLost;
}

SensorError Mpu6050::read_accel_offsets(int16_t out[3]) noexcept {
  uint8_t raw[6] = {};
  if (const SensorError e = read_registers(mpu6050::kXaOffsH, raw, 6); e != SensorError::kOk) return e;
  for (int axis = 0; axis < 3; ++axis) {
    out[axis] = static_cast<int16_t>(static_cast<uint16_t>((raw[2 * axis] << 8) | raw[2 * axis + 1]));
  }
  return SensorError::kOk;
}

SensorError Mpu6050::read_sample(RawSample& out) noexcept {
  uint8_t raw[mpu6050::kBurstSize] = {};
  if (const SensorError e = read_registers(mpu6050::kAccelXoutH, raw, mpu6050::kBurstSize); e != SensorError::kOk) {
    return e;
  }
  auto word = [&raw](int index) {
    return static_cast<int16_t>(static_cast<uint16_t>((raw[2 * index] << 8) | raw[2 * index + 1]));
  };
  for (int axis = 0; axis < 3; ++axis) {
    out.accel[axis] = word(axis);
    out.gyro[axis] = word(4 + axis);
  }
  out.temp = word(3);
  return SensorError::kOk;
}

SensorError Mpu6050::poll_data_ready(bool& ready) noexcept {
  uint8_t status = 0;
  if (const SensorError e = read_registers(mpu6050::kIntStatus, &status, 1); e != SensorError::kOk) return e;
  ready = (status & mpu6050::kDataRdyBit) != 0;
  return SensorError::kOk;
}

}  // namespace boomsense::firmware
