// Host virtual IMU package: the real firmware core driving the simulated
// MPU-6050, paced to real time, writing frames to a pseudo-terminal or a
// file descriptor. What the demo and the integration tests use in place of
// hardware (docs/firmware.md).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "boomsense/firmware/imu_app.hpp"
#include "boomsense/firmware/sim_mpu6050.hpp"
#include "boomsense/sim/motion_source.hpp"

namespace boomsense::virtual_imu {

// Factory offsets that make equation 1 yield `serial` exactly (each offset
// one byte of the serial, all non-negative): the virtual unit of serial N
// computes serial N with the same code as the hardware.
struct FactoryOffsets {
  int16_t x, y, z;
};
FactoryOffsets offsets_for_serial(uint32_t serial);

// The crane simulator's truth for one unit, as the simulated sensor's motion
// source. Times: device microseconds since power-on -> simulator seconds.
class SimUnitMotion final : public firmware::MotionSource {
 public:
  SimUnitMotion(sim::UnitMotionSource& source, int unit) : source_(source), unit_(unit) {}
  firmware::MotionSample sample(uint64_t t_us) noexcept override;

 private:
  sim::UnitMotionSource& source_;
  int unit_;
};

// A scheduled fault: KIND@START_S[+DURATION_S], KIND one of missing, stuck
// (SDA held low, released by recovery), short (SDA held low for the
// duration), hang, nack, reset.
struct FaultEvent {
  enum class Kind { kMissing, kStuck, kShort, kHang, kNack, kReset } kind;
  double start_s = 0.0;
  double duration_s = 0.0;
};
// Throws std::invalid_argument with a one-line reason.
FaultEvent parse_fault(const std::string& text);

// A pseudo-terminal whose slave side is held open in raw mode (so the line
// discipline never echoes and a reader may come and go); frames are written
// whole to the master or dropped when the reader lags by more than one
// tty buffer.
class PtySerial final : public firmware::SerialOut {
 public:
  // Creates the pty; `link` (may be empty) becomes a symlink to the slave. An
  // existing path that is not a symlink is never replaced (throws).
  explicit PtySerial(const std::string& link);
  ~PtySerial();
  PtySerial(const PtySerial&) = delete;
  PtySerial& operator=(const PtySerial&) = delete;

  bool can_write(size_t size) noexcept override;
  void write(const uint8_t* data, size_t size) noexcept override;
  void flush() noexcept override {}

  const std::string& slave_path() const { return slave_path_; }
  uint64_t bytes_dropped() const { return bytes_dropped_; }

 private:
  int master_fd_ = -1;
  int slave_fd_ = -1;
  std::string slave_path_;
  std::string link_;
  uint64_t bytes_dropped_ = 0;
};

// Writes to a file descriptor (stdout, a pipe), blocking.
class FdSerial final : public firmware::SerialOut {
 public:
  explicit FdSerial(int fd) : fd_(fd) {}
  bool can_write(size_t) noexcept override { return !broken_; }
  void write(const uint8_t* data, size_t size) noexcept override;
  void flush() noexcept override {}
  bool broken() const { return broken_; }

 private:
  int fd_;
  bool broken_ = false;
};

}  // namespace boomsense::virtual_imu
