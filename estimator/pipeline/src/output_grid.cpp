#include "boomsense/pipeline/output_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace boomsense::pipeline {

OutputGrid::OutputGrid(OutputGridParams params) : params_(params) {
  if (!(params_.period_s > 0)) throw std::invalid_argument("output grid period must be positive");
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
