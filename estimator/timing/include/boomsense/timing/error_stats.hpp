// Error statistics of design document section 4.3.3 / 5.1: for errors
// e = estimate - reference (eq. 7), the mean, RMSE, largest magnitude and the
// percentiles a box plot shows (Figure 12: median, 25th and 75th). Used for
// joint-angle errors and for clock-alignment errors alike.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace boomsense::timing {

struct ErrorStats {
  size_t count = 0;       // finite errors used
  size_t non_finite = 0;  // NaN/inf errors skipped
  double mean = 0.0;
  double rmse = 0.0;     // sqrt(mean(e^2))
  double std_dev = 0.0;  // population standard deviation
  double min = 0.0;
  double max = 0.0;
  double max_abs = 0.0;
  double p5 = 0.0, p25 = 0.0, p50 = 0.0, p75 = 0.0, p95 = 0.0;  // of the signed error
  double abs_p95 = 0.0, abs_p99 = 0.0;                          // of |e|
};

// All zero with count 0 when no finite error is given. Cannot fail.
ErrorStats compute_error_stats(std::span<const double> errors);

// Percentile p in [0, 100] of sorted values, linear interpolation between
// closest ranks (Hyndman & Fan type 7, as numpy's default). 0 if empty.
double percentile_sorted(std::span<const double> sorted, double p) noexcept;

}  // namespace boomsense::timing
