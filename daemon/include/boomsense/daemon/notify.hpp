// The systemd notify protocol (sd_notify(3), libsystemd), behind one small
// class so the daemons' loops only say what happened: ready() once the
// device or the sockets are open, status() with a human line for
// `systemctl status`, watchdog() from every loop turn (a ping goes out at
// most every half WatchdogSec, so a loop stuck longer than WatchdogSec
// stops the pings and systemd restarts the service), stopping() at the end.
// Without NOTIFY_SOCKET (not started by systemd with Type=notify) every
// call does nothing; without WATCHDOG_USEC no pings are sent.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace boomsense::daemon {

class Notifier {
 public:
  // Reads NOTIFY_SOCKET and WATCHDOG_USEC (sd_watchdog_enabled) once.
  Notifier();

  bool enabled() const { return enabled_; }
  // The watchdog timeout systemd asked for (WatchdogSec), if any.
  std::optional<int64_t> watchdog_timeout_us() const { return watchdog_us_; }

  void ready(std::string_view status);
  void status(std::string_view status);
  // `now_us`: the monotonic clock. Pings at most every half timeout.
  void watchdog(int64_t now_us);
  void stopping(std::string_view status);

  uint64_t watchdog_pings() const { return pings_; }

 private:
  void send(const char* text);

  bool enabled_ = false;
  std::optional<int64_t> watchdog_us_;
  int64_t next_ping_us_ = 0;
  uint64_t pings_ = 0;
};

}  // namespace boomsense::daemon
