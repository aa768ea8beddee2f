#include "boomsense/daemon/log.hpp"

#include <unistd.h>

#include <cstdlib>

namespace boomsense::daemon {
namespace {
std::string& program() {
  static std::string name = "boomsense";
  return name;
}
const char* level_name(LogLevel level) {
  switch (level) {
    case LogLevel::kError: return "error";
    case LogLevel::kWarning: return "warning";
    case LogLevel::kNotice: return "notice";
    case LogLevel::kInfo: return "info";
    case LogLevel::kDebug: return "debug";
  }
  return "info";
}
}  // namespace

void set_log_program(std::string name) { program() = std::move(name); }

void log_line(LogLevel level, std::string_view message) {
  static const bool journal = std::getenv("JOURNAL_STREAM") != nullptr;
  std::string line;
  if (journal) {
    line = fmt::format("<{}>{}\n", static_cast<int>(level), message);
  } else {
    line = fmt::format("{}: {}: {}\n", program(), level_name(level), message);
  }
  // One write per line; a short write to a full pipe is not retried (a log
  // must never stall the forwarding loop).
  [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, line.data(), line.size());
}

std::string escape_for_log(std::string_view bytes, size_t max_bytes) {
  std::string out;
  const size_t n = bytes.size() < max_bytes ? bytes.size() : max_bytes;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c >= 0x20 && c < 0x7F && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      out += fmt::format("\\x{:02x}", static_cast<unsigned>(c));
    }
  }
  if (n < bytes.size()) out += fmt::format("...({} bytes)", bytes.size());
  return out;
}

}  // namespace boomsense::daemon
