// The one check of every numeric command-line option of the project (issue
// 14): the value must be a finite number inside the option's range. CLI11's
// own Range lets NaN through (every comparison with NaN is false) and says
// nothing of infinity, and an unchecked `--duration inf` runs until memory
// runs out. Used as `->check(cli::in_range(0.0, 86400.0))`; the error is
// CLI11's one line: "--duration: must be a finite number in 0..86400, not 'inf'".
#pragma once

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

namespace boomsense::cli {

namespace detail {
inline std::string number_text(double v) {
  std::string s = std::to_string(v);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  return s;
}
}  // namespace detail

// A finite number in [lo, hi] (integers and decimals alike).
inline CLI::Validator in_range(double lo, double hi) {
  const std::string range = detail::number_text(lo) + ".." + detail::number_text(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(begin, &end);
        const bool number = end != begin && *end == '\0' && errno != ERANGE;
        if (!number || !std::isfinite(v) || v < lo || v > hi)
          return "must be a finite number in " + range + ", not '" + text + "'";
        return {};
      },
      "in " + range, "finite range");
}

// 0 (the option's "off" or "no limit") or a finite number in [lo, hi].
inline CLI::Validator zero_or_in_range(double lo, double hi) {
  const CLI::Validator inner = in_range(lo, hi);
  const std::string range = detail::number_text(lo) + ".." + detail::number_text(hi);
  return CLI::Validator(
      [inner, range](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end != text.c_str() && *end == '\0' && v == 0.0) return {};
        std::string copy = text;
        if (inner(copy).empty()) return {};
        return "must be 0 or a finite number in " + range + ", not '" + text + "'";
      },
      "0 or in " + range, "finite range or 0");
}

}  // namespace boomsense::cli
