// How every long-running process of the project stops (boomsense-client,
// boomsense-server, `boomsense sim --live`, boomsense-virtual-imu): SIGINT
// and SIGTERM ask it to, and its loop sees stop_requested(); SIGPIPE and
// SIGXFSZ are ignored, so a peer that went away or a file-size limit is a
// write error the caller reports, never a silent kill.
#pragma once

#include <csignal>

#include <unistd.h>

namespace boomsense::cli {

// kInterrupt: a blocking call returns EINTR on the signal, so a poll() loop
// sees the stop at once (the daemons); kRestart: blocking calls restart
// (SA_RESTART), for loops whose writes must not fail on a signal.
enum class OnStopSignal { kInterrupt, kRestart };

namespace detail {
inline volatile std::sig_atomic_t stop_flag = 0;
inline volatile std::sig_atomic_t stop_wake_fd = -1;
inline void on_stop_signal(int) {
  stop_flag = 1;
  if (stop_wake_fd >= 0) {
    const char c = 1;
    [[maybe_unused]] const ssize_t n = ::write(stop_wake_fd, &c, 1);
  }
}
}  // namespace detail

inline void install_stop_signals(OnStopSignal mode) {
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGXFSZ, SIG_IGN);
  struct sigaction sa {};
  sa.sa_handler = detail::on_stop_signal;
  sa.sa_flags = mode == OnStopSignal::kRestart ? SA_RESTART : 0;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// A descriptor (a pipe's write end) that gets one byte per stop signal, to
// wake a poll() that does not watch for EINTR.
inline void wake_on_stop(int fd) { detail::stop_wake_fd = fd; }

inline bool stop_requested() { return detail::stop_flag != 0; }

}  // namespace boomsense::cli
