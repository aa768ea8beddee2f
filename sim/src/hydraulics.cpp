#include "boomsense/sim/hydraulics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace boomsense::sim {
namespace {
constexpr double kPi = std::numbers::pi;
}

JointCompliance::JointCompliance(const JointTrack& track, double frequency_hz, double zeta) {
  if (!(frequency_hz > 0.0)) return;
  const double w = 2.0 * kPi * frequency_hz;
  // Poles of s^2 + 2 zeta w s + w^2 (zeta < 1: a complex pair).
  const double wd = w * std::sqrt(std::max(1e-12, 1.0 - zeta * zeta));
  p1_ = {-zeta * w, wd};
  p2_ = {-zeta * w, -wd};
  // The free response decays as e^{-zeta w tau}: after 16 time constants it is
  // below 1e-7 of its start.
  window_s_ = 16.0 / (zeta * w);
  for (const Move& m : track.moves()) {
    const double r_in = m.ramp_s, r_out = m.ramp_out_s;
    const double v = (m.to - m.from) / (m.duration_s - r_in / 2.0 - r_out / 2.0);  // cruise rate
    if (v == 0.0) continue;
    // Ramp in: q_c'' = v pi / (2 r) sin(pi tau / r); ramp out: the negative.
    bumps_.push_back(Bump{m.t0_s, r_in, v * kPi / (2.0 * r_in), {}, {}, {}, {}});
    bumps_.push_back(Bump{m.t0_s + m.duration_s - r_out, r_out, -v * kPi / (2.0 * r_out), {}, {}, {}, {}});
  }
  for (Bump& b : bumps_) {
    b.w = {0.0, kPi / b.ramp_s};
    // 1 / ((s - iW)(s - p1)(s - p2)) = a0 / (s - iW) + a1 / (s - p1) + a2 / (s - p2).
    b.a0 = 1.0 / ((b.w - p1_) * (b.w - p2_));
    b.a1 = 1.0 / ((p1_ - b.w) * (p1_ - p2_));
    b.a2 = 1.0 / ((p2_ - b.w) * (p2_ - p1_));
    max_ramp_s_ = std::max(max_ramp_s_, b.ramp_s);
  }
  std::sort(bumps_.begin(), bumps_.end(), [](const Bump& a, const Bump& b) { return a.t0_s < b.t0_s; });
}

double JointCompliance::response(const Bump& b, double tau) const {
  if (tau <= 0.0) return 0.0;
  return std::imag(b.a0 * std::exp(b.w * tau) + b.a1 * std::exp(p1_ * tau) + b.a2 * std::exp(p2_ * tau));
}

double JointCompliance::at(double t_s) const {
  if (bumps_.empty()) return 0.0;
  const double from = t_s - window_s_ - max_ramp_s_;
  auto it = std::lower_bound(bumps_.begin(), bumps_.end(), from, [](const Bump& b, double t) { return b.t0_s < t; });
  double e = 0.0;
  for (; it != bumps_.end() && it->t0_s < t_s; ++it) {
    const double tau = t_s - it->t0_s;
    // The half-sine bump on [0, r] is sin(W tau) u(tau) + sin(W (tau - r)) u(tau - r)
    // (W r = pi), so its response is R(tau) + R(tau - r); e'' + ... = -q_c''.
    e -= it->accel * (response(*it, tau) + response(*it, tau - it->ramp_s));
  }
  return e;
}

}  // namespace boomsense::sim
