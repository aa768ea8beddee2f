// The serial line an IMU package is attached to, behind a small interface so
// the server loop runs the same on a real USB serial device, a pty and a test
// double.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <termios.h>

namespace boomsense::server {

struct ReadResult {
  enum class Status { kData, kWouldBlock, kLost };
  Status status = Status::kWouldBlock;
  size_t size = 0;  // bytes read when kData
  int error = 0;    // errno when kLost (0: end of file / hangup)
};

class SerialLine {
 public:
  virtual ~SerialLine() = default;
  // Opens the device; returns an empty string on success, else the reason.
  virtual std::string open() = 0;
  virtual void close() = 0;
  virtual bool is_open() const = 0;
  // The file descriptor to poll for input (valid while open).
  virtual int fd() const = 0;
  // Nonblocking read of at most `capacity` bytes.
  virtual ReadResult read(uint8_t* buffer, size_t capacity) = 0;
  virtual const std::string& name() const = 0;
};

// Maps a standard baud rate (50 .. 4000000) to its termios constant.
std::optional<speed_t> baud_to_speed(uint32_t baud);

// A tty opened raw with termios: 8N1, no flow control, no echo, no CR/LF
// translation (0x0D is the frame delimiter and must arrive untouched).
// The Teensy's USB serial ignores the rate; a real UART uses it. A path that
// is not a tty (a FIFO) is read as it is.
class TermiosSerialLine final : public SerialLine {
 public:
  TermiosSerialLine(std::string path, speed_t speed);
  ~TermiosSerialLine() override;
  TermiosSerialLine(const TermiosSerialLine&) = delete;
  TermiosSerialLine& operator=(const TermiosSerialLine&) = delete;

  std::string open() override;
  void close() override;
  bool is_open() const override { return fd_ >= 0; }
  int fd() const override { return fd_; }
  ReadResult read(uint8_t* buffer, size_t capacity) override;
  const std::string& name() const override { return path_; }

 private:
  std::string path_;
  speed_t speed_;
  int fd_ = -1;
};

}  // namespace boomsense::server
