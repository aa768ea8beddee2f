#pragma once

#include <cmath>

namespace boomsense::impacts::testing {

template <typename Sink>
void run_samples(const SyntheticBoom& boom, const std::vector<Strike>& strikes, double duration_s, uint32_t seed,
                 Sink&& sink, double motion_mps2, double motion_hz) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> unit_normal(0.0, 1.0);
  const auto steps = static_cast<long>(duration_s / boom.sample_period_s);
  constexpr double kPi = 3.14159265358979323846;
  for (long i = 0; i < steps; ++i) {
    for (int u = 1; u <= kUnitCount; ++u) {
      const auto k = static_cast<size_t>(u - 1);
      const double t = static_cast<double>(i) * boom.sample_period_s + boom.phase_s[k];
      UnitSample s;
      s.unit = u;
      s.t_s = t;
      s.accel_mps2 = {boom.noise_mps2[k] * unit_normal(rng) + motion_mps2 * std::sin(2 * kPi * motion_hz * t),
                      boom.noise_mps2[k] * unit_normal(rng), 9.81 + boom.noise_mps2[k] * unit_normal(rng)};
      double transient = std::abs(motion_mps2 * std::sin(2 * kPi * motion_hz * t));
      for (const Strike& st : strikes) {
        if (!boom.hears[k]) continue;
        const double tau = t - boom.arrival_s(st.span, st.position, u, st.t_s);
        if (tau < 0 || tau > 0.4) continue;
        // Rises within ~2 ms, rings at the mount's frequency, decays in 60 ms.
        const double env = boom.amplitude(st.span, st.position, u, st.strength_mps2) * (1.0 - std::exp(-tau / 0.0008)) *
                           std::exp(-tau / 0.06);
        s.accel_mps2[0] += env * std::sin(2 * kPi * boom.ring_hz[k] * tau);
        s.accel_mps2[1] += 0.6 * env * std::cos(2 * kPi * boom.ring_hz[k] * tau);
        transient += env;
      }
      s.transient_mps2 = transient;
      sink(s);
    }
  }
}

}  // namespace boomsense::impacts::testing
