#include "boomsense/pipeline/output_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace boomsense::pipeline {

OutputGrid::OutputGrid(OutputGridParams params)
    : params_(params), period_us_(static_cast<int64_t>(std::llround(params.period_s * 1e6))) {
  if (period_us_ <= 0) throw std::invalid_argument("output grid period must be at least 1 us");
}

int64_t OutputGrid::to_us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

int64_t OutputGrid::first_at_or_after(int64_t t_us) const {
  // ceil(t / period) * period, for either sign of t
  const int64_t q = t_us / period_us_;
  return (t_us % period_us_ != 0 && t_us > 0 ? q + 1 : q) * period_us_;
}

std::optional<double> OutputGrid::watermark(std::span<const std::optional<double>> latest_s, double newest_s) const {
  std::optional<double> w;
  for (const auto& t : latest_s) {
    if (!t || *t < newest_s - params_.max_unit_lag_s) continue;
    w = w ? std::min(*w, *t) : *t;
  }
  return w;
}

}  // namespace boomsense::pipeline
