#include "boomsense/impacts/locator.hpp"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "boomsense/protocol/json_integer.hpp"

namespace boomsense::impacts {
namespace {

size_t ui(int unit) { return static_cast<size_t>(unit - 1); }
constexpr double kInf = std::numeric_limits<double>::infinity();

// Huber's rho: quadratic within k sigmas, linear beyond.
double huber(double z, double k) {
  const double a = std::abs(z);
  return a <= k ? 0.5 * a * a : k * a - 0.5 * k * k;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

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

PerSpan path_shares(int span, double position, int unit) {
  PerSpan c{};
  if (unit <= span) {
    c[static_cast<size_t>(span - 1)] = position;
    for (int j = unit; j < span; ++j) c[static_cast<size_t>(j - 1)] = 1.0;
  } else {
    c[static_cast<size_t>(span - 1)] = 1.0 - position;
    for (int j = span + 1; j < unit; ++j) c[static_cast<size_t>(j - 1)] = 1.0;
  }
  return c;
}

double BoomArc::span_length_m(int span) const { return unit_arc_m[ui(span + 1)] - unit_arc_m[ui(span)]; }

double BoomArc::arc_of(int span, double position) const {
  return unit_arc_m[ui(span)] + position * span_length_m(span);
}

void BoomArc::span_of(double arc_m, int& span, double& position) const {
  span = kSpanCount;
  for (int k = 1; k <= kSpanCount; ++k) {
    if (arc_m <= unit_arc_m[ui(k + 1)]) {
      span = k;
      break;
    }
  }
  position = std::clamp((arc_m - unit_arc_m[ui(span)]) / span_length_m(span), 0.0, 1.0);
}

// ---------------------------------------------------------------- design document

int DesignDocumentLocator::decide_span(const ImpactEvent& e) {
  const int p = e.primary_unit;
  const auto dt = [&](int unit) -> double {
    if (unit < 1 || unit > kUnitCount || !e.units[ui(unit)].detected) return kInf;
    return e.units[ui(unit)].crossing_s - e.units[ui(p)].crossing_s;
  };
  switch (p) {
    case 1: return 1;  // the tool end: span 1
    case 2: return 2;  // too close to call: always the upper span (toward unit 3)
    case 3: {          // base side: half the difference plus 4 ms
      const double tip = dt(2), base = dt(4) / 2.0 + 0.004;
      return tip <= base ? 2 : 3;
    }
    case 4: {  // tip side difference divided by three
      const double tip = dt(3) / 3.0, base = dt(5);
      return tip <= base ? 3 : 4;
    }
    case 5: return dt(4) < 0.0035 ? 4 : 5;
    default: return 5;  // unit 6: the chassis end
  }
}

DesignDocumentLocator DesignDocumentLocator::fit(const std::vector<CalibrationStrike>& strikes) {
  struct Acc {
    std::vector<double> dt, pos;
  };
  std::array<std::array<Acc, 2>, kUnitCount> acc;
  for (const auto& s : strikes) {
    const int p = s.event.primary_unit;
    if (p < 1 || p > kUnitCount) continue;
    // Primary unit not at either end of the span: discarded (section 4.4.2).
    int side = -1;
    if (s.span == p)
      side = 1;
    else if (s.span == p - 1)
      side = 0;
    if (side < 0) continue;
    const int neighbour = side == 0 ? p - 1 : p + 1;
    if (neighbour < 1 || neighbour > kUnitCount || !s.event.units[ui(neighbour)].detected) continue;
    const double dt = s.event.units[ui(neighbour)].crossing_s - s.event.units[ui(p)].crossing_s;
    acc[ui(p)][static_cast<size_t>(side)].dt.push_back(dt);
    acc[ui(p)][static_cast<size_t>(side)].pos.push_back(s.position);
  }
  DesignDocumentLocator loc;
  int fitted = 0;
  for (size_t u = 0; u < acc.size(); ++u) {
    for (size_t side = 0; side < 2; ++side) {
      const Acc& a = acc[u][side];
      Line& line = loc.lines_[u][side];
      line.count = static_cast<int>(a.dt.size());
      if (a.dt.size() < 2) continue;
      double mt = 0, mp = 0;
      for (size_t i = 0; i < a.dt.size(); ++i) {
        mt += a.dt[i];
        mp += a.pos[i];
      }
      mt /= static_cast<double>(a.dt.size());
      mp /= static_cast<double>(a.dt.size());
      double sxx = 0, sxy = 0;
      for (size_t i = 0; i < a.dt.size(); ++i) {
        sxx += (a.dt[i] - mt) * (a.dt[i] - mt);
        sxy += (a.dt[i] - mt) * (a.pos[i] - mp);
      }
      line.fitted = true;
      line.slope_per_s = sxx > 0 ? sxy / sxx : 0.0;
      line.offset = mp - line.slope_per_s * mt;
      line.max_dt_s = *std::max_element(a.dt.begin(), a.dt.end());
      ++fitted;
    }
  }
  if (fitted == 0)
    throw std::runtime_error(
        "design-document locator: no (primary unit, side) has 2 or more strikes with a detecting neighbour");
  return loc;
}

ImpactLocation DesignDocumentLocator::locate(const ImpactEvent& e) const {
  ImpactLocation out;
  const int p = e.primary_unit;
  if (p < 1 || p > kUnitCount) return out;
  out.span = decide_span(e);
  const int side = out.span == p ? 1 : 0;
  const Line& line = lines_[ui(p)][static_cast<size_t>(side)];
  const int neighbour = side == 0 ? p - 1 : p + 1;
  if (!line.fitted) {
    out.position = side == 1 ? 0.25 : 0.75;  // no fit: the half next to the primary unit
  } else {
    const bool seen = neighbour >= 1 && neighbour <= kUnitCount && e.units[ui(neighbour)].detected;
    const double dt = seen ? e.units[ui(neighbour)].crossing_s - e.units[ui(p)].crossing_s : line.max_dt_s;
    out.position = std::clamp(line.offset + line.slope_per_s * dt, 0.0, 1.0);
  }
  out.located = true;
  return out;
}

void DesignDocumentLocator::to_json(nlohmann::json& out) const {
  out = nlohmann::json::array();
  for (size_t u = 0; u < lines_.size(); ++u)
    for (size_t side = 0; side < 2; ++side) {
      const Line& l = lines_[u][side];
      out.push_back({{"primary_unit", u + 1},
                     {"side", side == 0 ? "tip" : "base"},
                     {"fitted", l.fitted},
                     {"offset", l.offset},
                     {"slope_per_s", l.slope_per_s},
                     {"max_dt_s", l.max_dt_s},
                     {"strikes", l.count}});
    }
}

DesignDocumentLocator DesignDocumentLocator::from_json(const nlohmann::json& in) {
  DesignDocumentLocator loc;
  for (const auto& j : in) {
    const int unit = static_cast<int>(protocol::json_integer(j.at("primary_unit"), "design_document: primary_unit", 1, kUnitCount));
    const std::string side = j.at("side").get<std::string>();
    if (unit < 1 || unit > kUnitCount || (side != "tip" && side != "base"))
      throw std::runtime_error("design_document: bad primary_unit or side");
    Line& l = loc.lines_[ui(unit)][side == "tip" ? 0u : 1u];
    l.fitted = j.at("fitted").get<bool>();
    l.offset = j.at("offset").get<double>();
    l.slope_per_s = j.at("slope_per_s").get<double>();
    l.max_dt_s = j.at("max_dt_s").get<double>();
    l.count = static_cast<int>(protocol::json_integer(j.at("strikes"), "design_document: strikes", 0, 1'000'000));
  }
  return loc;
}

// ---------------------------------------------------------------- wave model

std::string WaveTerms::name() const {
  std::string s;
  const auto add = [&](const char* t) { s += (s.empty() ? "" : "+") + std::string(t); };
  if (timing) add("timing");
  if (amplitude) add("amplitude");
  return s.empty() ? "none" : s;
}

namespace {

// The regression features of an event for span k: (t_k - t_k+1) in ms and
// log(A_k / A_k+1); false when either end unit did not detect.
bool span_features(const ImpactEvent& e, int span, std::array<double, 3>& f) {
  const UnitOnset& a = e.units[ui(span)];
  const UnitOnset& b = e.units[ui(span + 1)];
  if (!a.detected || !b.detected || a.peak_mps2 <= 0 || b.peak_mps2 <= 0) return false;
  f = {1.0, (a.onset_s - b.onset_s) * 1e3, std::log(a.peak_mps2 / b.peak_mps2)};
  return true;
}

}  // namespace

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

double WaveModel::cost_at(const ImpactEvent& e, int span, double position, double span2_scale) const {
  const double k = params_.huber_k;
  std::array<double, kUnitCount> rt{}, ra{}, st{};
  int n = 0;
  double wsum = 0, t0 = 0, s0 = 0;
  for (int u = 1; u <= kUnitCount; ++u) {
    const UnitOnset& o = e.units[ui(u)];
    if (!o.detected) continue;
    const PerSpan c = path_shares(span, position, u);
    double tau = fit_.delay_s[ui(u)] + fit_.snr_bias_s / std::max(o.snr, 1.0), lam = fit_.coupling[ui(u)];
    for (size_t j = 0; j < c.size(); ++j) {
      tau += c[j] * fit_.travel_s[j] * (j == 1 ? span2_scale : 1.0);
      lam -= c[j] * fit_.attenuation[j];
    }
    const size_t i = static_cast<size_t>(n);
    st[i] = std::hypot(fit_.timing_sigma0_s, fit_.timing_sigma_snr_s / std::max(o.snr, 1.0));
    rt[i] = (o.onset_s - e.time_s) - tau;
    ra[i] = std::log(std::max(o.peak_mps2, 1e-9)) - lam;
    const double w = 1.0 / (st[i] * st[i]);
    t0 += w * rt[i];
    wsum += w;
    s0 += ra[i];
    ++n;
  }
  if (n == 0) return kInf;
  t0 /= wsum;
  s0 /= n;
  // One Huber reweighting of t0 so a single bad pick does not drag it.
  {
    double num = 0, den = 0;
    for (int i = 0; i < n; ++i) {
      const auto ii = static_cast<size_t>(i);
      const double z = std::abs(rt[ii] - t0) / st[ii];
      const double w = (z <= k ? 1.0 : k / z) / (st[ii] * st[ii]);
      num += w * rt[ii];
      den += w;
    }
    t0 = num / den;
  }
  double cost = 0;
  for (int i = 0; i < n; ++i) {
    const auto ii = static_cast<size_t>(i);
    if (params_.terms.timing) cost += huber((rt[ii] - t0) / st[ii], k);
    if (params_.terms.amplitude) cost += huber((ra[ii] - s0) / fit_.amplitude_sigma, k);
  }
  return cost / n;
}

ImpactLocation WaveModel::locate(const ImpactEvent& e, const LocatorContext& context) const {
  ImpactLocation out;
  if (e.detected_count() < 2) return out;
  double best = kInf;
  const int steps = std::max(params_.grid_per_span, 2);
  for (int span = 1; span <= kSpanCount; ++span)
    for (int i = 0; i <= steps; ++i) {
      const double p = static_cast<double>(i) / steps;
      const double c = cost_at(e, span, p, context.span2_scale);
      if (c < best) {
        best = c;
        out.span = span;
        out.position = p;
      }
    }
  out.cost = best;
  out.model_position = out.position;
  out.position = position_by(fit_.position_mode[ui(out.span)], e, out.span, out.position);
  out.located = fit_.max_cost <= 0 || best <= fit_.max_cost;
  // The unit nearest a strike hears it first: a first unit that is not at
  // an end of the span found, clearly ahead of both ends (by more than two
  // sigmas of their picks), is not a strike there (section 4.4.2 discards
  // such events: "all of these were unintentional detections caused by rapid
  // crane motions").
  const int primary = e.primary_unit;
  if (out.located && primary >= 1 && primary <= kUnitCount && primary != out.span && primary != out.span + 1) {
    double lead = kInf;
    for (int end : {out.span, out.span + 1}) {
      const UnitOnset& o = e.units[ui(end)];
      if (!o.detected) continue;
      const double sigma = std::hypot(fit_.timing_sigma0_s, fit_.timing_sigma_snr_s / std::max(o.snr, 1.0));
      lead = std::min(lead, (o.onset_s - fit_.delay_s[ui(end)]) -
                                (e.units[ui(primary)].onset_s - fit_.delay_s[ui(primary)]) - 2.0 * sigma);
    }
    if (lead > 0) out.located = false;
  }
  return out;
}

double WaveModel::position_by(PositionMode mode, const ImpactEvent& e, int span, double model_position) const {
  const auto k = ui(span);
  if (mode == PositionMode::kMean && fit_.mean_fitted[k]) return fit_.mean_position[k];
  std::array<double, 3> f{};
  if (mode == PositionMode::kRegression && fit_.regression_fitted[k] && span_features(e, span, f)) {
    const auto& w = fit_.regression[k];
    return std::clamp(w[0] + w[1] * f[1] + w[2] * f[2], 0.0, 1.0);
  }
  return model_position;
}

std::optional<double> WaveModel::span2_travel_observed(const ImpactEvent& e, const ImpactLocation& loc) const {
  const UnitOnset& u2 = e.units[1];
  const UnitOnset& u3 = e.units[2];
  constexpr double kMinSnr = 8.0;  // a weak pick is too late to measure 3-6 ms with
  if (!loc.located || loc.span == 2 || !u2.detected || !u3.detected || u2.snr < kMinSnr || u3.snr < kMinSnr)
    return std::nullopt;
  const auto arrival = [&](const UnitOnset& o, int unit) {
    return o.onset_s - fit_.delay_s[ui(unit)] - fit_.snr_bias_s / std::max(o.snr, 1.0);
  };
  const double t2 = arrival(u2, 2), t3 = arrival(u3, 3);
  return loc.span == 1 ? t3 - t2 : t2 - t3;
}

void WaveModel::to_json(nlohmann::json& out) const {
  nlohmann::json reg = nlohmann::json::array(), mean = nlohmann::json::array(), mode = nlohmann::json::array();
  for (size_t k = 0; k < kSpanCount; ++k) {
    reg.push_back(fit_.regression_fitted[k] ? nlohmann::json(fit_.regression[k]) : nlohmann::json(nullptr));
    mean.push_back(fit_.mean_fitted[k] ? nlohmann::json(fit_.mean_position[k]) : nlohmann::json(nullptr));
    const PositionMode m = fit_.position_mode[k];
    mode.push_back(m == PositionMode::kModel ? "model" : m == PositionMode::kRegression ? "regression" : "mean");
  }
  out = {{"terms", {{"timing", params_.terms.timing}, {"amplitude", params_.terms.amplitude}}},
         {"position_mode", mode},
         {"mean_position", mean},
         {"huber_k", params_.huber_k},
         {"grid_per_span", params_.grid_per_span},
         {"travel_s", fit_.travel_s},
         {"span2_length_m", fit_.span2_length_m},
         {"delay_s", fit_.delay_s},
         {"snr_bias_s", fit_.snr_bias_s},
         {"timing_sigma0_s", fit_.timing_sigma0_s},
         {"timing_sigma_snr_s", fit_.timing_sigma_snr_s},
         {"attenuation", fit_.attenuation},
         {"coupling", fit_.coupling},
         {"amplitude_sigma", fit_.amplitude_sigma},
         {"regression", reg},
         {"max_cost", fit_.max_cost},
         {"strikes", fit_.strikes},
         {"timing_rms_s", fit_.timing_rms_s},
         {"amplitude_rms", fit_.amplitude_rms}};
}

WaveModel WaveModel::from_json(const nlohmann::json& in) {
  WaveModel m;
  const auto& t = in.at("terms");
  m.params_.terms.timing = t.at("timing").get<bool>();
  m.params_.terms.amplitude = t.at("amplitude").get<bool>();
  m.params_.huber_k = in.at("huber_k").get<double>();
  m.params_.grid_per_span = static_cast<int>(protocol::json_integer(in.at("grid_per_span"), "wave: grid_per_span", 2, 10000));
  if (m.params_.huber_k <= 0 || m.params_.grid_per_span < 2 || m.params_.grid_per_span > 10000)
    throw std::runtime_error("wave: huber_k must be > 0 and grid_per_span in 2..10000");
  m.fit_.travel_s = in.at("travel_s").get<PerSpan>();
  m.fit_.span2_length_m = in.at("span2_length_m").get<double>();
  m.fit_.delay_s = in.at("delay_s").get<PerUnit>();
  m.fit_.snr_bias_s = in.at("snr_bias_s").get<double>();
  m.fit_.timing_sigma0_s = in.at("timing_sigma0_s").get<double>();
  m.fit_.timing_sigma_snr_s = in.at("timing_sigma_snr_s").get<double>();
  m.fit_.attenuation = in.at("attenuation").get<PerSpan>();
  m.fit_.coupling = in.at("coupling").get<PerUnit>();
  m.fit_.amplitude_sigma = in.at("amplitude_sigma").get<double>();
  if (!(m.fit_.timing_sigma0_s > 0) || !(m.fit_.amplitude_sigma > 0))
    throw std::runtime_error("wave: timing_sigma0_s and amplitude_sigma must be > 0");
  const auto& reg = in.at("regression");
  if (!reg.is_array() || reg.size() != kSpanCount) throw std::runtime_error("wave: regression must hold 5 entries");
  for (size_t k = 0; k < kSpanCount; ++k) {
    if (reg[k].is_null()) continue;
    m.fit_.regression[k] = reg[k].get<std::array<double, 3>>();
    m.fit_.regression_fitted[k] = true;
  }
  const auto& mean = in.at("mean_position");
  const auto& mode = in.at("position_mode");
  if (!mean.is_array() || mean.size() != kSpanCount || !mode.is_array() || mode.size() != kSpanCount)
    throw std::runtime_error("wave: mean_position and position_mode must hold 5 entries");
  for (size_t k = 0; k < kSpanCount; ++k) {
    if (!mean[k].is_null()) {
      m.fit_.mean_position[k] = mean[k].get<double>();
      m.fit_.mean_fitted[k] = true;
    }
    const std::string md = mode[k].get<std::string>();
    if (md == "model")
      m.fit_.position_mode[k] = PositionMode::kModel;
    else if (md == "regression")
      m.fit_.position_mode[k] = PositionMode::kRegression;
    else if (md == "mean")
      m.fit_.position_mode[k] = PositionMode::kMean;
    else
      throw std::runtime_error("wave: position_mode must be model, regression or mean, not \"" + md + "\"");
  }
  m.fit_.max_cost = in.at("max_cost").get<double>();
  m.fit_.strikes = in.contains("strikes") ? static_cast<int>(protocol::json_integer(in.at("strikes"), "wave: strikes", 0, 1'000'000)) : 0;
  m.fit_.timing_rms_s = in.value("timing_rms_s", 0.0);
  m.fit_.amplitude_rms = in.value("amplitude_rms", 0.0);
  return m;
}

// ---------------------------------------------------------------- span 2 tracker

Span2Tracker::Span2Tracker(double reference_travel_s, int window)
    : reference_s_(reference_travel_s), window_(std::max(window, 1)) {}

void Span2Tracker::observe(double travel_s) {
  if (!std::isfinite(travel_s) || travel_s <= 0) return;
  recent_.push_back(travel_s);
  if (static_cast<int>(recent_.size()) > window_) recent_.erase(recent_.begin());
  ++count_;
}

double Span2Tracker::scale() const {
  if (recent_.empty() || !(reference_s_ > 0)) return 1.0;
  // The telescope's stroke is about 1.5 m on a 1.8 m span: scales outside
  // 0.4..2.5 are picks, not extensions.
  return std::clamp(median(recent_) / reference_s_, 0.4, 2.5);
}

}  // namespace boomsense::impacts
