#include "boomsense/daemon/notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>
#include <string>

namespace boomsense::daemon {

namespace {
// STATUS= is one line: a newline would start another assignment.
std::string one_line(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return out;
}
}  // namespace

Notifier::Notifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && socket[0] != '\0';
  uint64_t usec = 0;
  // > 0: WATCHDOG_USEC is set (and WATCHDOG_PID, if set, is this process).
  if (enabled_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_us_ = static_cast<int64_t>(usec);
}

void Notifier::send(const char* text) {
  if (enabled_) sd_notify(0, text);
}

void Notifier::ready(std::string_view status) { send(("READY=1\nSTATUS=" + one_line(status)).c_str()); }

void Notifier::status(std::string_view status) { send(("STATUS=" + one_line(status)).c_str()); }

void Notifier::watchdog(int64_t now_us) {
  if (!watchdog_us_ || now_us < next_ping_us_) return;
  send("WATCHDOG=1");
  ++pings_;
  next_ping_us_ = now_us + *watchdog_us_ / 2;
}

void Notifier::stopping(std::string_view status) { send(("STOPPING=1\nSTATUS=" + one_line(status)).c_str()); }

}  // namespace boomsense::daemon
