// Latency histogram: 10 us bins up to 100 ms (bounded memory, any run length).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace boomsense::live {

class LatencyHistogram {
 public:
  void add_us(int64_t latency_us);
  uint64_t count() const { return count_; }
  // Upper edge of the bin holding the p-quantile (0 < p <= 1), microseconds.
  double quantile_us(double p) const;
  double max_us() const { return static_cast<double>(max_us_); }
  double sum_us() const { return static_cast<double>(sum_us_); }
  // Observations below `bound_us` (exact for a multiple of kBin_us up to
  // kBins * kBin_us; beyond that, the count of all up to the overflow bin).
  uint64_t count_below_us(int64_t bound_us) const;

  static constexpr int64_t kBin_us = 10;
  static constexpr size_t kBins = 10'000;

 private:
  std::array<uint64_t, kBins + 1> bins_{};  // last: overflow
  uint64_t count_ = 0;
  int64_t max_us_ = 0;
  int64_t sum_us_ = 0;
};

}  // namespace boomsense::live
