#include "boomsense/daemon/prometheus.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace boomsense::daemon {

namespace {

bool valid_name(std::string_view name) {
  if (name.empty()) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':';
    if (!alpha && !(i > 0 && c >= '0' && c <= '9')) return false;
  }
  return true;
}

// HELP text escapes \ and newline; label values also escape ".
std::string escape(std::string_view s, bool quote) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (quote && c == '"') {
      out += "\\\"";
    } else {
      out += c;
    }
  }
  return out;
}

const char* type_name(PrometheusText::Type t) {
  switch (t) {
    case PrometheusText::Type::kCounter: return "counter";
    case PrometheusText::Type::kGauge: return "gauge";
    case PrometheusText::Type::kHistogram: return "histogram";
  }
  return "untyped";
}

}  // namespace

std::string prometheus_number(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  // Shortest text that reads back as the same double (fmt's default).
  return fmt::format("{}", value);
}

void PrometheusText::scalar(std::string_view name, Type type, std::string_view help, uint64_t value) {
  family(name, type, help);
  sample(name, {}, value);
}

void PrometheusText::family(std::string_view name, Type type, std::string_view help) {
  if (!valid_name(name)) throw std::logic_error(fmt::format("bad metric name '{}'", name));
  text_ += fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, escape(help, false), name, type_name(type));
}

void PrometheusText::labels_and_value(std::string_view name, const PrometheusLabels& labels, std::string_view value) {
  if (!valid_name(name)) throw std::logic_error(fmt::format("bad metric name '{}'", name));
  text_ += name;
  if (!labels.empty()) {
    text_ += '{';
    for (size_t i = 0; i < labels.size(); ++i) {
      if (!valid_name(labels[i].first)) throw std::logic_error(fmt::format("bad label name '{}'", labels[i].first));
      if (i > 0) text_ += ',';
      text_ += fmt::format("{}=\"{}\"", labels[i].first, escape(labels[i].second, true));
    }
    text_ += '}';
  }
  text_ += ' ';
  text_ += value;
  text_ += '\n';
}

void PrometheusText::sample(std::string_view name, const PrometheusLabels& labels, double value) {
  labels_and_value(name, labels, prometheus_number(value));
}

void PrometheusText::sample(std::string_view name, const PrometheusLabels& labels, uint64_t value) {
  labels_and_value(name, labels, fmt::format("{}", value));
}

void PrometheusText::histogram(std::string_view name, const PrometheusLabels& labels,
                               const std::vector<double>& upper_bounds, const std::vector<uint64_t>& cumulative_counts,
                               double sum, uint64_t count) {
  const std::string bucket = fmt::format("{}_bucket", name);
  PrometheusLabels with_le = labels;
  with_le.emplace_back("le", "");
  for (size_t i = 0; i < upper_bounds.size() && i < cumulative_counts.size(); ++i) {
    with_le.back().second = prometheus_number(upper_bounds[i]);
    sample(bucket, with_le, cumulative_counts[i]);
  }
  with_le.back().second = "+Inf";
  sample(bucket, with_le, count);
  sample(fmt::format("{}_sum", name), labels, sum);
  sample(fmt::format("{}_count", name), labels, count);
}

void PrometheusText::comment(std::string_view text) {
  text_ += "# ";
  text_ += text;
  text_ += '\n';
}

}  // namespace boomsense::daemon
