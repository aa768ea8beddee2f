// One-line log messages on stderr, journald-friendly: under systemd
// (JOURNAL_STREAM set) each line carries an sd-daemon "<N>" priority prefix
// that journald turns into the PRIORITY field; on a terminal the line reads
// "PROGRAM: LEVEL: message". Each message is one write(2), so lines from
// several processes sharing a terminal do not interleave mid-line.
#pragma once

#include <fmt/format.h>

#include <string>
#include <string_view>

namespace boomsense::daemon {

enum class LogLevel { kError = 3, kWarning = 4, kNotice = 5, kInfo = 6, kDebug = 7 };

void set_log_program(std::string name);
void log_line(LogLevel level, std::string_view message);

template <typename... Args>
void log(LogLevel level, fmt::format_string<Args...> format, Args&&... args) {
  log_line(level, fmt::format(format, std::forward<Args>(args)...));
}

// Printable rendering of untrusted bytes for a log line: non-printables as
// \xHH, at most `max_bytes` input bytes (then "...(N bytes)").
std::string escape_for_log(std::string_view bytes, size_t max_bytes = 256);

}  // namespace boomsense::daemon
