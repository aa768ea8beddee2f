// IMU frame of ../shared/INTERFACES.md section 1: 24 bytes, big-endian.
//
// Freestanding: no heap, no exceptions, no RTTI, no I/O. The firmware core
// links this header and frame.cpp as they are.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace boomsense::protocol {

inline constexpr size_t kFrameSize = 24;
inline constexpr uint8_t kFrameDelimiter = 0x0D;
inline constexpr uint32_t kSerialMask = 0x00FFFFFFu;  // the frame carries 24 bits

// Scales of the MPU-6050 as the firmware configures it (section 1).
inline constexpr double kGravity_mps2 = 9.81;
inline constexpr double kAccelLsbPerG = 4096.0;   // +-8 g
inline constexpr double kGyroLsbPerDegps = 65.5;  // +-500 deg/s
inline constexpr double kTempLsbPerDegC = 340.0;
inline constexpr double kTempOffsetDegC = 36.53;

// One sample as the firmware reads it: raw integers, unscaled.
struct ImuFrame {
  uint32_t serial = 0;        // 24 significant bits
  int16_t accel_raw[3] = {};  // ax, ay, az
  int16_t gyro_raw[3] = {};   // gx, gy, gz
  int16_t temp_raw = 0;
  uint32_t device_us = 0;  // microseconds since power-on, wraps at 2^32

  friend bool operator==(const ImuFrame&, const ImuFrame&) = default;
};

// Sum of bytes [0, 22) modulo 65536 (section 1, bytes 22-23).
uint16_t frame_checksum(const uint8_t* bytes) noexcept;

// Writes exactly kFrameSize bytes. The serial is masked to 24 bits.
void encode_frame(const ImuFrame& frame, uint8_t* out) noexcept;

enum class FrameError : uint8_t { kOk, kBadDelimiter, kBadChecksum };
const char* to_string(FrameError error) noexcept;

// Parses exactly kFrameSize bytes; `out` is written only when kOk.
FrameError decode_frame(const uint8_t* in, ImuFrame& out) noexcept;

// Conversions to SI units: the one named place where raw integers become
// physical values (everything downstream takes SI).
constexpr double accel_raw_to_mps2(int32_t raw) noexcept {
  return static_cast<double>(raw) / kAccelLsbPerG * kGravity_mps2;
}
constexpr double gyro_raw_to_radps(int32_t raw) noexcept {
  return static_cast<double>(raw) / kGyroLsbPerDegps * (3.14159265358979323846 / 180.0);
}
constexpr double temp_raw_to_degC(int32_t raw) noexcept {
  return static_cast<double>(raw) / kTempLsbPerDegC + kTempOffsetDegC;
}

}  // namespace boomsense::protocol
