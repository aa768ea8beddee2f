// MPU-6050 driver over the abstract I2C bus. Every call is one or a few bus
// transactions, each bounded by Mpu6050Settings::timeout_us: nothing here
// waits for the sensor (the design document's known fault, section 3.3.1,
// was an initialisation that hung on a missing sensor).
#pragma once

#include <stdint.h>

#include "boomsense/firmware/hal.hpp"

namespace boomsense::firmware {

enum class SensorError : uint8_t {
  kOk,
  kNack,         // no acknowledge (sensor missing, unpowered, wrong address)
  kTimeout,      // a transaction exceeded its timeout
  kBusStuck,     // SDA held low
  kWrongWhoAmI,  // something answers, but not an MPU-6050
  kConfigLost,   // configuration read back differs (sensor reset or brown-out)
};
const char* to_string(SensorError error) noexcept;
SensorError to_sensor_error(I2cStatus status) noexcept;

struct Mpu6050Settings {
  uint8_t address = 0x68;
  // DLPF_CFG 1: accelerometer 184 Hz, gyroscope 188 Hz bandwidth, about 2 ms
  // delay; the gyroscope output rate is then 1 kHz, so SMPLRT_DIV 0 gives
  // 1 kHz samples with the filter below the 500 Hz Nyquist frequency.
  uint8_t dlpf_cfg = 1;
  uint8_t smplrt_div = 0;
  bool data_ready_interrupt = false;  // INT pin pulses on every new sample
  bool external_sync = false;         // FSYNC latched into TEMP_OUT_L bit 0
  uint32_t timeout_us = 2000;         // per transaction
};

struct RawSample {
  int16_t accel[3] = {};
  int16_t temp = 0;
  int16_t gyro[3] = {};

  friend bool operator==(const RawSample&, const RawSample&) = default;
  bool all_zero() const noexcept {
    return accel[0] == 0 && accel[1] == 0 && accel[2] == 0 && temp == 0 && gyro[0] == 0 && gyro[1] == 0 && gyro[2] == 0;
  }
};

// Provisional serial number, design document equation 1:
//   Ns = 2^16 * oX + 2^8 * oY + oZ
// with o_i the signed 16-bit factory accelerometer offsets, evaluated in
// 64-bit two's complement. The frame carries 24 bits: the serial is Ns modulo
// 2^24, i.e. exactly the three low bytes the original program sent
// (Appendix A, Table A1: "largest, middle, smallest byte of serial number").
constexpr uint32_t serial_from_offsets(int16_t ox, int16_t oy, int16_t oz) noexcept {
  const int64_t ns = 65536 * static_cast<int64_t>(ox) + 256 * static_cast<int64_t>(oy) + oz;
  return static_cast<uint32_t>(static_cast<uint64_t>(ns) & 0x00FFFFFFu);
}

class Mpu6050 {
 public:
  Mpu6050(I2cBus& bus, const Mpu6050Settings& settings) noexcept : bus_(bus), settings_(settings) {}

  // WHO_AM_I check, wake with PLL on the X gyro, ranges, filter, rate,
  // optional interrupt/sync, then reads the configuration back.
  SensorError init() noexcept;
  // Reads the three factory accelerometer offsets (registers 0x06-0x0B).
  SensorError read_accel_offsets(int16_t out[3]) noexcept;
  // One 14-byte burst read: accelerometer, temperature, gyroscope.
  SensorError read_sample(RawSample& out) noexcept;
  // Reads the configuration back: kConfigLost if the sensor was reset.
  SensorError verify_config() noexcept;
  // INT_STATUS DATA_RDY_INT (cleared by the read).
  SensorError poll_data_ready(bool& ready) noexcept;

  const Mpu6050Settings& settings() const noexcept { return settings_; }

 private:
  SensorError write_register(uint8_t reg, uint8_t value) noexcept;
  SensorError read_registers(uint8_t reg, uint8_t* out, uint8_t count) noexcept;
  uint8_t expected_config() const noexcept;

  I2cBus& bus_;
  Mpu6050Settings settings_;
};

}  // namespace boomsense::firmware
