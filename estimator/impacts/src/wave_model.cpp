#include "boomsense/impacts/wave_model.hpp"

#include <nlohmann/json.hpp>

#include <stdexcept>

#include "boomsense/protocol/json_integer.hpp"
#include "locator_internal.hpp"

namespace boomsense::impacts {

using namespace detail;  // the locators' shared helpers (locator_internal.hpp)

std::string WaveTerms::name() const {
  std::string s;
  const auto add = [&](const char* t) { s += (s.empty() ? "" : "+") + std::string(t); };
  if (timing) add("timing");
  if (amplitude) add("amplitude");
  return s.empty() ? "none" : s;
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

}  // namespace boomsense::impacts
