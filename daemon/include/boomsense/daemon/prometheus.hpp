// The Prometheus text exposition format, version 0.0.4 (the one both
// daemons answer: the client's page server on GET /metrics, the server's
// command channel on `metrics`):
//   # HELP name text
//   # TYPE name counter|gauge|histogram
//   name{label="value",...} number
// A family's HELP and TYPE come before its samples, and all samples of a
// family are together. Label values are escaped (\\ \" \n), numbers are
// written so that a parser reads them back exactly (integers as integers,
// NaN and infinities as NaN, +Inf, -Inf).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace boomsense::daemon {

inline constexpr char kPrometheusContentType[] = "text/plain; version=0.0.4; charset=utf-8";

using PrometheusLabels = std::vector<std::pair<std::string, std::string>>;

class PrometheusText {
 public:
  enum class Type { kCounter, kGauge, kHistogram };

  // Starts a family: its HELP and TYPE lines. `name` must match
  // [a-zA-Z_:][a-zA-Z0-9_:]* (a programming error otherwise: std::logic_error).
  void family(std::string_view name, Type type, std::string_view help);
  // One sample of the current family (for a histogram, name is the family's
  // name plus _bucket, _sum or _count).
  void sample(std::string_view name, const PrometheusLabels& labels, double value);
  void sample(std::string_view name, const PrometheusLabels& labels, uint64_t value);
  // A family of one unlabelled sample.
  void scalar(std::string_view name, Type type, std::string_view help, uint64_t value);
  // A histogram in one go: cumulative counts for each upper bound (seconds,
  // ascending), then +Inf = count, _sum and _count.
  void histogram(std::string_view name, const PrometheusLabels& labels, const std::vector<double>& upper_bounds,
                 const std::vector<uint64_t>& cumulative_counts, double sum, uint64_t count);
  // Appends a comment line (e.g. "# EOF"), written as it is after "# ".
  void comment(std::string_view text);

  const std::string& text() const { return text_; }

 private:
  void labels_and_value(std::string_view name, const PrometheusLabels& labels, std::string_view value);
  std::string text_;
};

// "1", "0.25", "NaN", "+Inf": the number as the exposition format writes it.
std::string prometheus_number(double value);

}  // namespace boomsense::daemon
