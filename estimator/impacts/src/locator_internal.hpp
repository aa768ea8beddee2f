// What the impact locators share inside boomsense_impacts: index helpers,
// Huber's rho, the median and a span's regression features. Internal: not
// installed with the library's headers. (No Eigen here: only the wave
// model's fit needs it, and Eigen is the slow part of every compile.)
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "boomsense/impacts/locator_types.hpp"

namespace boomsense::impacts::detail {

inline size_t ui(int unit) { return static_cast<size_t>(unit - 1); }
constexpr double kInf = std::numeric_limits<double>::infinity();

// Huber's rho: quadratic within k sigmas, linear beyond.
inline double huber(double z, double k) {
  const double a = std::abs(z);
  return a <= k ? 0.5 * a * a : k * a - 0.5 * k * k;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}


// The regression features of an event for span k: (t_k - t_k+1) in ms and
// log(A_k / A_k+1); false when either end unit did not detect.
inline bool span_features(const ImpactEvent& e, int span, std::array<double, 3>& f) {
  const UnitOnset& a = e.units[ui(span)];
  const UnitOnset& b = e.units[ui(span + 1)];
  if (!a.detected || !b.detected || a.peak_mps2 <= 0 || b.peak_mps2 <= 0) return false;
  f = {1.0, (a.onset_s - b.onset_s) * 1e3, std::log(a.peak_mps2 / b.peak_mps2)};
  return true;
}

}  // namespace boomsense::impacts::detail
