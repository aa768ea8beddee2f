#include "boomsense/virtual_imu/virtual_package.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace boomsense::virtual_imu {

using firmware::MotionSample;

FactoryOffsets offsets_for_serial(uint32_t serial) {
  if (serial > 0xFFFFFFu) throw std::invalid_argument("serial " + std::to_string(serial) + " does not fit 24 bits");
  return {static_cast<int16_t>((serial >> 16) & 0xFFu), static_cast<int16_t>((serial >> 8) & 0xFFu),
          static_cast<int16_t>(serial & 0xFFu)};
}

MotionSample SimUnitMotion::sample(uint64_t t_us) noexcept {
  MotionSample out;
  try {
    const sim::SensorTruth truth = source_.sample(unit_, static_cast<double>(t_us) * 1e-6);
    for (size_t axis = 0; axis < 3; ++axis) {
      out.specific_force_mps2[axis] = static_cast<float>(truth.specific_force_mps2[axis]);
      out.angular_rate_radps[axis] = static_cast<float>(truth.angular_rate_radps[axis]);
    }
    out.temperature_degC = static_cast<float>(truth.die_temp_degC);
  } catch (...) {
    // The sensor model is noexcept like the hardware: a simulator error
    // reads as a still sensor (the unit number was checked at start).
  }
  return out;
}

FaultEvent parse_fault(const std::string& text) {
  const size_t at = text.find('@');
  if (at == std::string::npos)
    throw std::invalid_argument("--fault '" + text + "': expected KIND@START_S[+DURATION_S]");
  const std::string kind = text.substr(0, at);
  FaultEvent event{FaultEvent::Kind::kMissing, 0.0, 0.0};
  if (kind == "missing")
    event.kind = FaultEvent::Kind::kMissing;
  else if (kind == "stuck")
    event.kind = FaultEvent::Kind::kStuck;
  else if (kind == "short")
    event.kind = FaultEvent::Kind::kShort;
  else if (kind == "hang")
    event.kind = FaultEvent::Kind::kHang;
  else if (kind == "nack")
    event.kind = FaultEvent::Kind::kNack;
  else if (kind == "reset")
    event.kind = FaultEvent::Kind::kReset;
  else
    throw std::invalid_argument("--fault '" + text + "': unknown kind '" + kind +
                                "' (missing|stuck|short|hang|nack|reset)");
  const std::string times = text.substr(at + 1);
  const size_t plus = times.find('+');
  try {
    size_t used = 0;
    const std::string start = times.substr(0, plus);
    event.start_s = std::stod(start, &used);
    if (used != start.size() || event.start_s < 0) throw std::invalid_argument("start");
    if (plus != std::string::npos) {
      const std::string duration = times.substr(plus + 1);
      event.duration_s = std::stod(duration, &used);
      if (used != duration.size() || event.duration_s < 0) throw std::invalid_argument("duration");
    }
  } catch (const std::exception&) {
    throw std::invalid_argument("--fault '" + text + "': bad time (seconds, e.g. missing@2+1.5)");
  }
  return event;
}

namespace {
std::string errno_text(const std::string& what) { return what + ": " + std::strerror(errno); }
}  // namespace

PtySerial::PtySerial(const std::string& link) : link_(link) {
  master_fd_ = posix_openpt(O_RDWR | O_NOCTTY);
  if (master_fd_ < 0) throw std::runtime_error(errno_text("posix_openpt"));
  if (grantpt(master_fd_) != 0 || unlockpt(master_fd_) != 0) {
    ::close(master_fd_);
    throw std::runtime_error(errno_text("grantpt/unlockpt"));
  }
  char name[128] = {};
  if (ptsname_r(master_fd_, name, sizeof(name)) != 0) {
    ::close(master_fd_);
    throw std::runtime_error(errno_text("ptsname_r"));
  }
  slave_path_ = name;
  // Holding the slave open keeps the line alive while no reader is attached,
  // and raw mode means no echo back into the master and no byte rewriting.
  slave_fd_ = ::open(name, O_RDWR | O_NOCTTY);
  if (slave_fd_ < 0) {
    ::close(master_fd_);
    throw std::runtime_error(errno_text(std::string("open ") + name));
  }
  termios tio{};
  if (tcgetattr(slave_fd_, &tio) == 0) {
    cfmakeraw(&tio);
    tcsetattr(slave_fd_, TCSANOW, &tio);
  }
  const int flags = fcntl(master_fd_, F_GETFL);
  fcntl(master_fd_, F_SETFL, flags | O_NONBLOCK);
  if (!link_.empty()) {
    struct stat st {};
    if (lstat(link_.c_str(), &st) == 0) {
      if (!S_ISLNK(st.st_mode)) {
        ::close(slave_fd_);
        ::close(master_fd_);
        throw std::runtime_error("--pty-link " + link_ + ": exists and is not a symlink; not replacing it");
      }
      ::unlink(link_.c_str());
    }
    if (::symlink(name, link_.c_str()) != 0) {
      ::close(slave_fd_);
      ::close(master_fd_);
      throw std::runtime_error(errno_text("--pty-link " + link_));
    }
  }
}

PtySerial::~PtySerial() {
  if (!link_.empty()) {
    char target[128] = {};
    const ssize_t n = ::readlink(link_.c_str(), target, sizeof(target) - 1);
    if (n > 0 && slave_path_ == std::string(target, static_cast<size_t>(n))) ::unlink(link_.c_str());
  }
  if (slave_fd_ >= 0) ::close(slave_fd_);
  if (master_fd_ >= 0) ::close(master_fd_);
}

bool PtySerial::can_write(size_t size) noexcept {
  // Bytes waiting in the slave's input queue: more than a few hundred frames
  // means nobody reads, and new frames are dropped whole (like the Teensy's
  // USB serial with no host).
  int queued = 0;
  if (ioctl(slave_fd_, FIONREAD, &queued) != 0) return true;
  const bool room = static_cast<size_t>(queued) + size <= 3072;
  if (!room) bytes_dropped_ += size;
  return room;
}

void PtySerial::write(const uint8_t* data, size_t size) noexcept {
  const ssize_t n = ::write(master_fd_, data, size);
  if (n < 0 || static_cast<size_t>(n) < size) bytes_dropped_ += size - (n > 0 ? static_cast<size_t>(n) : 0u);
}

void FdSerial::write(const uint8_t* data, size_t size) noexcept {
  while (size > 0 && !broken_) {
    const ssize_t n = ::write(fd_, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      broken_ = true;  // EPIPE: the reader went away
      return;
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
}

}  // namespace boomsense::virtual_imu
