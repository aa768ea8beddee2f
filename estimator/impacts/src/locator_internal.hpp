// What the impact locators share inside boomsense_impacts: index helpers,
// Huber's rho, the median, the IRLS the fits use, and a span's regression
// features. Internal: not installed with the library's headers.
#pragma once

#include <Eigen/Dense>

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

// Iteratively reweighted least squares with Huber weights on residuals
// scaled by `sigma` (per row); `prior` adds a small ridge on the first
// `n_prior` unknowns (spans no strike crossed stay near 0), as a fraction of
// the mean diagonal of the normal matrix.
inline Eigen::VectorXd irls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& sigma, int n_prior,
                     double prior, double huber_k, int iterations) {
  const Eigen::Index n = a.cols();
  Eigen::VectorXd w = sigma.array().inverse().square();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  for (int it = 0; it < iterations; ++it) {
    Eigen::MatrixXd ata = a.transpose() * w.asDiagonal() * a;
    // The prior is relative to the data's own weight, so it only decides
    // directions the data leave undetermined.
    const double scale = ata.diagonal().mean();
    for (int j = 0; j < n_prior; ++j) ata(j, j) += prior * scale;
    ata.diagonal().array() += 1e-12 * scale;
    x = ata.ldlt().solve(a.transpose() * w.asDiagonal() * b);
    const Eigen::VectorXd r = a * x - b;
    for (Eigen::Index k = 0; k < r.size(); ++k) {
      const double z = std::abs(r(k)) / sigma(k);
      w(k) = (z <= huber_k ? 1.0 : huber_k / z) / (sigma(k) * sigma(k));
    }
  }
  return x;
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
