#include "boomsense/replay/pty.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace boomsense::replay {
namespace {
[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what + ": " + std::strerror(errno)); }
}  // namespace

Pty::Pty(std::string link) : link_(std::move(link)) { open_master(); }

Pty::~Pty() {
  if (master_ >= 0) ::close(master_);
  if (!link_.empty()) ::unlink(link_.c_str());
}

void Pty::open_master() {
  const int fd = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) fail("posix_openpt");
  if (grantpt(fd) != 0 || unlockpt(fd) != 0) {
    ::close(fd);
    fail("grantpt/unlockpt");
  }
  char name[128] = {};
  if (ptsname_r(fd, name, sizeof name) != 0) {
    ::close(fd);
    fail("ptsname_r");
  }
  // On Linux, termios calls on the master set the slave's line discipline:
  // raw before anyone opens the slave, so no byte is ever translated.
  termios tio{};
  if (tcgetattr(fd, &tio) == 0) {
    cfmakeraw(&tio);
    tcsetattr(fd, TCSANOW, &tio);
  }
  master_ = fd;
  slave_path_ = name;
  if (!link_.empty()) {
    const std::string tmp = link_ + ".tmp" + std::to_string(getpid());
    ::unlink(tmp.c_str());
    if (::symlink(slave_path_.c_str(), tmp.c_str()) != 0) fail("symlink " + tmp);
    if (::rename(tmp.c_str(), link_.c_str()) != 0) fail("rename " + tmp + " -> " + link_);
  }
}

size_t Pty::write_all(const void* data, size_t size, int timeout_ms) {
  const auto* p = static_cast<const uint8_t*>(data);
  size_t done = 0;
  int waited_ms = 0;
  while (done < size) {
    const ssize_t n = ::write(master_, p + done, size - done);
    if (n >= 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (errno == EINTR) return done;  // a signal: let the caller check its stop flag
    if (errno != EAGAIN) fail("write " + slave_path_);
    if (waited_ms >= timeout_ms) return done;
    pollfd pfd{master_, POLLOUT, 0};
    ::poll(&pfd, 1, 10);
    waited_ms += 10;
  }
  return done;
}

void Pty::unplug() {
  if (!link_.empty()) ::unlink(link_.c_str());
  if (master_ >= 0) ::close(master_);
  master_ = -1;
}

void Pty::replug() {
  unplug();
  open_master();
}

}  // namespace boomsense::replay
