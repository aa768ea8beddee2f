#include "boomsense/impacts/wave_model.hpp"

#include <Eigen/Dense>

#include <map>
#include <stdexcept>

#include "locator_internal.hpp"

namespace boomsense::impacts {

using namespace detail;  // the locators' shared helpers (locator_internal.hpp)

namespace {

// Iteratively reweighted least squares with Huber weights on residuals
// scaled by `sigma` (per row); `prior` adds a small ridge on the first
// `n_prior` unknowns (spans no strike crossed stay near 0), as a fraction of
// the mean diagonal of the normal matrix.
Eigen::VectorXd irls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& sigma, int n_prior,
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

}  // namespace

// The calibration of the wave model (its run time: wave_model.cpp).
WaveModel WaveModel::fit(const std::vector<CalibrationStrike>& strikes, const Params& params) {
  std::vector<const CalibrationStrike*> used;
  for (const auto& s : strikes)
    if (s.event.detected_count() >= 2 && s.span >= 1 && s.span <= kSpanCount) used.push_back(&s);
  if (static_cast<int>(used.size()) < params.min_strikes)
    throw std::runtime_error("impact calibration: " + std::to_string(used.size()) +
                             " strikes seen by 2 or more units; at least " + std::to_string(params.min_strikes) +
                             " are needed");
  WaveModel model;
  model.params_ = params;
  Fit& fit = model.fit_;
  fit.strikes = static_cast<int>(used.size());

  // Span 2's travel time: one per series unless the ECU gave every strike's
  // extension (then one, scaled by each strike's span2_scale).
  const bool scale_known =
      std::all_of(used.begin(), used.end(), [](const CalibrationStrike* s) { return s->span2_length_m > 0; });
  if (scale_known) {
    std::vector<double> lengths;
    for (const auto* s : used) lengths.push_back(s->span2_length_m);
    fit.span2_length_m = median(lengths);
  }
  std::map<int, int> series_index;
  for (const auto* s : used) series_index.emplace(s->series, 0);
  int n_series = 0;
  for (auto& [id, idx] : series_index) idx = n_series++;
  const int n_t2 = scale_known ? 1 : n_series;

  // ---- timing: unknowns [T1, T3, T4, T5 | T2 per series | d2..d6 | b | t0 per strike]
  std::vector<std::array<double, 4>> rows;  // strike, unit, onset rel., snr
  for (size_t i = 0; i < used.size(); ++i)
    for (int u = 1; u <= kUnitCount; ++u) {
      const UnitOnset& o = used[i]->event.units[ui(u)];
      if (o.detected)
        rows.push_back(
            {static_cast<double>(i), static_cast<double>(u), o.onset_s - used[i]->event.time_s, std::max(o.snr, 1.0)});
    }
  const int n_fixed = 4 + n_t2, n_d = kUnitCount - 1;
  const int n_x = n_fixed + n_d + 1 + static_cast<int>(used.size());
  const auto m = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(m, n_x);
  Eigen::MatrixXd aa = Eigen::MatrixXd::Zero(m, kSpanCount + n_d + static_cast<Eigen::Index>(used.size()));
  Eigen::VectorXd b(m), ba(m), snr(m);
  const auto t_col = [&](int span, const CalibrationStrike& s) -> int {
    if (span == 1) return 0;
    if (span == 2) return 4 + (scale_known ? 0 : series_index.at(s.series));
    return span - 2;  // 3 -> 1, 4 -> 2, 5 -> 3
  };
  for (Eigen::Index r = 0; r < m; ++r) {
    const auto i = static_cast<size_t>(rows[static_cast<size_t>(r)][0]);
    const int u = static_cast<int>(rows[static_cast<size_t>(r)][1]);
    const CalibrationStrike& s = *used[i];
    const PerSpan c = path_shares(s.span, s.position, u);
    for (int j = 1; j <= kSpanCount; ++j) {
      const double share =
          c[static_cast<size_t>(j - 1)] * (j == 2 && scale_known ? s.span2_length_m / fit.span2_length_m : 1.0);
      a(r, t_col(j, s)) += share;
      // Amplitude: span 2's attenuation taken as one, whatever the extension.
      aa(r, j == 1 ? 0 : (j == 2 ? 4 : j - 2)) -= c[static_cast<size_t>(j - 1)];
    }
    if (u > 1) {
      a(r, n_fixed + u - 2) = 1.0;
      aa(r, 5 + u - 2) = 1.0;
    }
    snr(r) = rows[static_cast<size_t>(r)][3];
    a(r, n_fixed + n_d) = 1.0 / snr(r);
    a(r, n_fixed + n_d + 1 + static_cast<Eigen::Index>(i)) = 1.0;
    aa(r, 5 + n_d + static_cast<Eigen::Index>(i)) = 1.0;
    b(r) = rows[static_cast<size_t>(r)][2];
    ba(r) = std::log(std::max(s.event.units[ui(u)].peak_mps2, 1e-9));
  }
  // The noise model s0^2 + (c/snr)^2 is refitted from the residuals a few times.
  Eigen::VectorXd x;
  for (int outer = 0; outer < 4; ++outer) {
    Eigen::VectorXd sigma(m);
    for (Eigen::Index r = 0; r < m; ++r) sigma(r) = std::hypot(fit.timing_sigma0_s, fit.timing_sigma_snr_s / snr(r));
    x = irls(a, b, sigma, n_fixed, 1e-6, params.huber_k, 8);
    const Eigen::VectorXd res = a * x - b;
    std::vector<double> abs_res(static_cast<size_t>(m));
    for (Eigen::Index r = 0; r < m; ++r) abs_res[static_cast<size_t>(r)] = std::abs(res(r));
    const double clip = 5.0 * median(abs_res);
    Eigen::MatrixXd design(m, 2);
    Eigen::VectorXd target(m);
    for (Eigen::Index r = 0; r < m; ++r) {
      design(r, 0) = 1.0;
      design(r, 1) = 1.0 / (snr(r) * snr(r));
      target(r) = std::min(res(r) * res(r), clip * clip);
    }
    const Eigen::Vector2d cf = design.colPivHouseholderQr().solve(target);
    fit.timing_sigma0_s = std::sqrt(std::max(cf(0), 1e-8));
    fit.timing_sigma_snr_s = std::sqrt(std::max(cf(1), 1e-8));
  }
  fit.travel_s[0] = x(0);
  for (int j = 3; j <= kSpanCount; ++j) fit.travel_s[static_cast<size_t>(j - 1)] = x(j - 2);
  {
    std::vector<double> t2;
    for (int k = 0; k < n_t2; ++k) t2.push_back(x(4 + k));
    fit.travel_s[1] = median(t2);
  }
  fit.delay_s[0] = 0.0;
  for (int k = 0; k < n_d; ++k) fit.delay_s[static_cast<size_t>(k + 1)] = x(n_fixed + k);
  fit.snr_bias_s = x(n_fixed + n_d);
  {
    const Eigen::VectorXd res = a * x - b;
    fit.timing_rms_s = std::sqrt(res.squaredNorm() / static_cast<double>(m));
  }

  // ---- amplitude: unknowns [beta1, beta3, beta4, beta5, beta2 | g2..g6 | log S per strike]
  {
    Eigen::VectorXd sigma = Eigen::VectorXd::Constant(m, fit.amplitude_sigma);
    Eigen::VectorXd xa;
    for (int outer = 0; outer < 3; ++outer) {
      xa = irls(aa, ba, sigma, kSpanCount, 1e-4, params.huber_k, 10);
      const Eigen::VectorXd res = aa * xa - ba;
      std::vector<double> abs_res(static_cast<size_t>(m));
      for (Eigen::Index r = 0; r < m; ++r) abs_res[static_cast<size_t>(r)] = std::abs(res(r));
      fit.amplitude_sigma = std::max(1.4826 * median(abs_res), 0.02);
      sigma.setConstant(fit.amplitude_sigma);
    }
    fit.attenuation = {xa(0), xa(4), xa(1), xa(2), xa(3)};
    fit.coupling[0] = 0.0;
    for (int k = 0; k < n_d; ++k) fit.coupling[static_cast<size_t>(k + 1)] = xa(5 + k);
    fit.amplitude_rms = std::sqrt((aa * xa - ba).squaredNorm() / static_cast<double>(m));
  }

  // ---- per-span position regression (ridge on the slopes, not the intercept)
  for (int k = 1; k <= kSpanCount; ++k) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto* s : used) {
      std::array<double, 3> f{};
      if (s->span != k || !span_features(s->event, k, f)) continue;
      const Eigen::Vector3d v(f[0], f[1], f[2]);
      ata += v * v.transpose();
      atb += v * s->position;
      ++n;
    }
    {
      double sum = 0;
      int count = 0;
      for (const auto* s : used)
        if (s->span == k) {
          sum += s->position;
          ++count;
        }
      if (count >= 2) {
        fit.mean_position[static_cast<size_t>(k - 1)] = sum / count;
        fit.mean_fitted[static_cast<size_t>(k - 1)] = true;
      }
    }
    if (n < params.min_regression_strikes) continue;
    ata(1, 1) += params.ridge;
    ata(2, 2) += params.ridge;
    const Eigen::Vector3d w = ata.ldlt().solve(atb);
    fit.regression[static_cast<size_t>(k - 1)] = {w(0), w(1), w(2)};
    fit.regression_fitted[static_cast<size_t>(k - 1)] = true;
  }
  return model;
}

}  // namespace boomsense::impacts
