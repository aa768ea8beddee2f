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
  for (const Move& m : track.moves()) {
    const double r_in = m.ramp_s, r_out = m.ramp_out_s;
    const double v = (m.to - m.from) / (m.duration_s - r_in / 2.0 - r_out / 2.0);  // cruise rate
    if (v == 0.0) continue;
    // Ramp in: q_c'' = v pi / (2 r) sin(pi tau / r); ramp out: the negative.
    bumps_.push_back(Bump{m.t0_s, r_in, v * kPi / (2.0 * r_in), {}, {}, {}, {}, {}, {}});
    bumps_.push_back(Bump{m.t0_s + m.duration_s - r_out, r_out, -v * kPi / (2.0 * r_out), {}, {}, {}, {}, {}, {}});
  }
  for (Bump& b : bumps_) {
    b.w = {0.0, kPi / b.ramp_s};
    // 1 / ((s - iW)(s - p1)(s - p2)) = a0 / (s - iW) + a1 / (s - p1) + a2 / (s - p2).
    b.a0 = 1.0 / ((b.w - p1_) * (b.w - p2_));
    b.a1 = 1.0 / ((p1_ - b.w) * (p1_ - p2_));
    b.a2 = 1.0 / ((p2_ - b.w) * (p2_ - p1_));
  }
  std::sort(bumps_.begin(), bumps_.end(), [](const Bump& a, const Bump& b) { return a.t0_s < b.t0_s; });
  // Once over (tau >= r), a bump leaves -accel Im(a1 (1 + e^{-p1 r}) e^{p1 tau} + a2 (...) e^{p2 tau}).
  for (size_t k = 0; k < bumps_.size(); ++k) {
    Bump& b = bumps_[k];
    const std::complex<double> f1 = -b.accel * b.a1 * (1.0 + std::exp(-p1_ * b.ramp_s));
    const std::complex<double> f2 = -b.accel * b.a2 * (1.0 + std::exp(-p2_ * b.ramp_s));
    if (k == 0) {
      b.free1 = f1;
      b.free2 = f2;
    } else {
      const double gap = b.t0_s - bumps_[k - 1].t0_s;
      b.free1 = bumps_[k - 1].free1 * std::exp(p1_ * gap) + f1;
      b.free2 = bumps_[k - 1].free2 * std::exp(p2_ * gap) + f2;
    }
  }
}

double JointCompliance::response(const Bump& b, double tau) const {
  if (tau <= 0.0) return 0.0;
  const std::complex<double> e1 = std::exp(p1_ * tau);  // e^{p2 tau} = conj(e^{p1 tau})
  return std::imag(b.a0 * std::polar(1.0, b.w.imag() * tau) + b.a1 * e1 + b.a2 * std::conj(e1));
}

double JointCompliance::at(double t_s) const {
  if (bumps_.empty()) return 0.0;
  // The first bump not yet over; before it, every bump is over.
  auto it = std::upper_bound(bumps_.begin(), bumps_.end(), t_s,
                             [](double t, const Bump& b) { return t < b.t0_s + b.ramp_s; });
  double e = 0.0;
  if (it != bumps_.begin()) {
    const Bump& done = *(it - 1);
    const double tau = t_s - done.t0_s;
    const std::complex<double> e1 = std::exp(p1_ * tau);
    e += std::imag(done.free1 * e1 + done.free2 * std::conj(e1));
  }
  // A bump in progress (at most one: they do not overlap): only its first
  // half-sine term has started. e'' + ... = -q_c''.
  if (it != bumps_.end() && it->t0_s < t_s) e -= it->accel * response(*it, t_s - it->t0_s);
  return e;
}

}  // namespace boomsense::sim
