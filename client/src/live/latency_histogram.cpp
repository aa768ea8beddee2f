#include "boomsense/live/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace boomsense::live {

void LatencyHistogram::add_us(int64_t latency_us) {
  if (latency_us < 0) latency_us = 0;
  const auto bin = static_cast<size_t>(latency_us / kBin_us);
  ++bins_[std::min(bin, kBins)];
  ++count_;
  max_us_ = std::max(max_us_, latency_us);
  sum_us_ += latency_us;
}

uint64_t LatencyHistogram::count_below_us(int64_t bound_us) const {
  if (bound_us <= 0) return 0;
  const auto bins = std::min(static_cast<size_t>(bound_us / kBin_us), kBins);
  uint64_t n = 0;
  for (size_t i = 0; i < bins; ++i) n += bins_[i];
  return n;
}

double LatencyHistogram::quantile_us(double p) const {
  if (count_ == 0) return 0;
  const auto rank = static_cast<uint64_t>(std::ceil(p * static_cast<double>(count_)));
  uint64_t seen = 0;
  for (size_t i = 0; i <= kBins; ++i) {
    seen += bins_[i];
    if (seen >= rank && bins_[i] > 0) {
      if (i == kBins) return max_us();
      return std::min(static_cast<double>((static_cast<int64_t>(i) + 1) * kBin_us), max_us());
    }
  }
  return max_us();
}

}  // namespace boomsense::live
