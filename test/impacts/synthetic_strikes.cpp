#include "synthetic_strikes.hpp"

#include <algorithm>
#include <cmath>

namespace boomsense::impacts::testing {

double SyntheticBoom::arrival_s(int span, double position, int unit, double t0) const {
  const PerSpan c = path_shares(span, position, unit);
  double t = t0 + delay_s[static_cast<size_t>(unit - 1)];
  for (size_t j = 0; j < c.size(); ++j) t += c[j] * travel_s[j] * (j == 1 ? span2_scale : 1.0);
  return t;
}

double SyntheticBoom::amplitude(int span, double position, int unit, double strength) const {
  const PerSpan c = path_shares(span, position, unit);
  double l = coupling[static_cast<size_t>(unit - 1)];
  for (size_t j = 0; j < c.size(); ++j) l -= c[j] * attenuation[j];
  return strength * std::exp(l);
}

ImpactEvent model_event(const SyntheticBoom& boom, const Strike& strike, std::mt19937& rng, double pick_sigma_s) {
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  ImpactEvent e;
  e.trigger_s = strike.t_s;
  for (int u = 1; u <= kUnitCount; ++u) {
    const auto k = static_cast<size_t>(u - 1);
    if (!boom.hears[k]) continue;
    const double peak =
        boom.amplitude(strike.span, strike.position, u, strike.strength_mps2) * std::exp(0.15 * unit_normal(rng));
    const double snr = peak / boom.noise_mps2[k];
    if (snr < 3.5) continue;
    UnitOnset& o = e.units[k];
    o.detected = true;
    o.peak_mps2 = peak;
    o.snr = snr;
    o.noise_mps2 = boom.noise_mps2[k];
    o.onset_s = boom.arrival_s(strike.span, strike.position, u, strike.t_s) +
                std::hypot(pick_sigma_s, 0.004 / snr) * unit_normal(rng);
    o.crossing_s = o.onset_s + 0.001;
  }
  int primary = -1;
  for (int u = 0; u < kUnitCount; ++u)
    if (e.units[static_cast<size_t>(u)].detected &&
        (primary < 0 || e.units[static_cast<size_t>(u)].onset_s < e.units[static_cast<size_t>(primary)].onset_s))
      primary = u;
  e.primary_unit = primary + 1;
  e.time_s = primary >= 0 ? e.units[static_cast<size_t>(primary)].onset_s : strike.t_s;
  e.magnitude_mps2 = primary >= 0 ? e.units[static_cast<size_t>(primary)].peak_mps2 : 0.0;
  return e;
}

std::vector<CalibrationStrike> calibration_row(const SyntheticBoom& boom, const std::vector<double>& positions,
                                               int series, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> strength(12.0, 50.0);
  std::vector<CalibrationStrike> out;
  double t = 10.0;
  for (int s = 0; s < series; ++s) {
    for (int span = 1; span <= kSpanCount; ++span)
      for (double p : positions) {
        CalibrationStrike c;
        c.event = model_event(boom, {span, p, t, strength(rng)}, rng);
        c.span = span;
        c.position = p;
        c.series = s;
        if (c.event.detected_count() >= 2) out.push_back(c);
        t += 2.5;
      }
    t += 20.0;
  }
  return out;
}

}  // namespace boomsense::impacts::testing
