#include "boomsense/server/serial_line.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace boomsense::server {

std::optional<speed_t> baud_to_speed(uint32_t baud) {
  switch (baud) {
    case 50: return B50;
    case 75: return B75;
    case 110: return B110;
    case 134: return B134;
    case 150: return B150;
    case 200: return B200;
    case 300: return B300;
    case 600: return B600;
    case 1200: return B1200;
    case 1800: return B1800;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 576000: return B576000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1152000: return B1152000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
    case 2500000: return B2500000;
    case 3000000: return B3000000;
    case 3500000: return B3500000;
    case 4000000: return B4000000;
    default: return std::nullopt;
  }
}

TermiosSerialLine::TermiosSerialLine(std::string path, speed_t speed) : path_(std::move(path)), speed_(speed) {}

TermiosSerialLine::~TermiosSerialLine() { close(); }

std::string TermiosSerialLine::open() {
  close();
  // O_NOCTTY: a tty must never become the daemon's controlling terminal (a
  // hangup would then signal us); O_NONBLOCK: reads come from poll().
  const int fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0 && errno == EBUSY) return "in use by another process (exclusive mode)";  // another's TIOCEXCL
  if (fd < 0) return std::strerror(errno);
  // A regular file, /dev/null or a pipe is not a unit: reading it would
  // loop on end-of-file or forward whatever it holds.
  if (!::isatty(fd)) {
    ::close(fd);
    return "not a terminal (a serial device such as /dev/ttyACM0 is expected)";
  }
  // One reader per device: two servers on one tty would each get part of
  // the bytes. flock() holds between any two processes (root included);
  // TIOCEXCL also refuses other programs' opens (except root's).
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    return err == EWOULDBLOCK ? std::string("in use by another process (locked)")
                              : std::string("cannot lock: ") + std::strerror(err);
  }
  ::ioctl(fd, TIOCEXCL);
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    const std::string reason = std::string("cannot read the line settings: ") + std::strerror(errno);
    ::close(fd);
    return reason;
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  cfsetispeed(&tio, speed_);
  cfsetospeed(&tio, speed_);
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    const std::string reason = std::string("cannot configure the line: ") + std::strerror(errno);
    ::close(fd);
    return reason;
  }
  fd_ = fd;
  return {};
}

void TermiosSerialLine::close() {
  if (fd_ >= 0) {
    ::ioctl(fd_, TIOCNXCL);  // the next open (this server's reopen, or another program) is not refused
    ::close(fd_);
  }
  fd_ = -1;
}

ReadResult TermiosSerialLine::read(uint8_t* buffer, size_t capacity) {
  ReadResult result;
  if (fd_ < 0) {
    result.status = ReadResult::Status::kLost;
    return result;
  }
  for (;;) {
    const ssize_t n = ::read(fd_, buffer, capacity);
    if (n > 0) {
      result.status = ReadResult::Status::kData;
      result.size = static_cast<size_t>(n);
      return result;
    }
    if (n == 0) {  // end of file: the other side hung up
      result.status = ReadResult::Status::kLost;
      return result;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      result.status = ReadResult::Status::kWouldBlock;
      return result;
    }
    result.status = ReadResult::Status::kLost;
    result.error = errno;
    return result;
  }
}

}  // namespace boomsense::server
