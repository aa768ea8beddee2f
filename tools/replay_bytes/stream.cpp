#include "boomsense/replay/stream.hpp"

#include <cmath>

namespace boomsense::replay {

protocol::ImuFrame generated_frame(uint32_t serial, uint64_t index, double rate_hz) {
  protocol::ImuFrame f;
  f.serial = serial & protocol::kSerialMask;
  const double t_s = static_cast<double>(index) / rate_hz;
  const auto wobble = [&](double amplitude, double freq_hz, double phase) {
    return static_cast<int16_t>(std::lround(amplitude * std::sin(2.0 * 3.14159265358979 * freq_hz * t_s + phase)));
  };
  f.accel_raw[0] = wobble(40.0, 0.7, 0.0);
  f.accel_raw[1] = wobble(40.0, 0.3, 1.0);
  f.accel_raw[2] = static_cast<int16_t>(4096 + wobble(20.0, 1.1, 2.0));  // +1 g on z
  f.gyro_raw[0] = wobble(30.0, 0.5, 0.5);
  f.gyro_raw[1] = wobble(30.0, 0.2, 1.5);
  f.gyro_raw[2] = wobble(30.0, 0.9, 2.5);
  // About 25 deg C, drifting: raw = (T - 36.53) * 340 (INTERFACES 1).
  f.temp_raw = static_cast<int16_t>(-3920 + static_cast<int>(index % 200));
  if (index % 7 == 3) {
    f.accel_raw[0] = 0x0D0D;  // delimiter bytes inside the data
    f.gyro_raw[1] = 0x0D00;
  }
  f.device_us = static_cast<uint32_t>(static_cast<uint64_t>(std::llround(t_s * 1e6)) & 0xFFFFFFFFu);
  return f;
}

bool FaultInjector::inject(uint64_t index, const uint8_t* next_frame, std::vector<uint8_t>& out, bool* corrupt_frame) {
  *corrupt_frame = false;
  if (settings_.every_n_frames == 0 || index == 0 || index % settings_.every_n_frames != 0) return false;
  if (count_++ % 2 == 0) {
    // A copy of the next frame with one payload byte changed: its checksum
    // fails, so the server must drop it and still accept the real one.
    uint8_t bad[protocol::kFrameSize];
    for (size_t i = 0; i < protocol::kFrameSize; ++i) bad[i] = next_frame[i];
    const size_t at = 4 + rng_() % 14;
    bad[at] = static_cast<uint8_t>(bad[at] ^ (1u << (rng_() % 8)));
    out.insert(out.end(), bad, bad + protocol::kFrameSize);
    *corrupt_frame = true;
  } else {
    const size_t n = 1 + rng_() % 40;
    for (size_t i = 0; i < n; ++i) {
      out.push_back(i % 5 == 0 ? protocol::kFrameDelimiter : static_cast<uint8_t>(rng_()));
    }
  }
  return true;
}

}  // namespace boomsense::replay
