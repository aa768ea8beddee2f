#include "boomsense/sim/waves.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace boomsense::sim {
namespace {
constexpr double kPi = std::numbers::pi;
}

double flexural_phase_speed_mps(double kappa, double f_hz) { return kappa * std::sqrt(2.0 * kPi * f_hz); }
double flexural_group_speed_mps(double kappa, double f_hz) { return 2.0 * flexural_phase_speed_mps(kappa, f_hz); }

double half_sine_spectrum(double f_hz, double contact_s) {
  const double x = 2.0 * f_hz * contact_s;
  if (std::abs(1.0 - x) < 1e-6) return kPi / 4.0;  // the removable singularity at f = 1 / (2 T)
  return std::abs(std::cos(kPi * f_hz * contact_s) / (1.0 - x * x));
}

ImpactWaves::ImpactWaves(const WaveSource& src, const WavePath& path, const WaveParams& p, const WaveGeometry& geo,
                         Rng& rng)
    : t0_s_(src.t_s), kappa_(path.kappa_m_per_sqrt_s) {
  const auto n = static_cast<size_t>(std::max(1, p.components));
  // Log-spaced band centres and the source's weights, normalised to sum 1 so
  // that the components add up to about the peak at the source.
  std::vector<double> f(n), weight(n);
  double sum = 0.0;
  for (size_t j = 0; j < n; ++j) {
    f[j] =
        p.band_hz[0] * std::pow(p.band_hz[1] / p.band_hz[0], (static_cast<double>(j) + 0.5) / static_cast<double>(n));
    weight[j] = half_sine_spectrum(f[j], src.contact_s) * std::pow(f[j] / f[0], p.source_spectrum_exponent);
    sum += weight[j];
  }
  for (auto& w : weight) w /= sum;
  const Eigen::Vector3d dir = src.direction_base.normalized();
  double longest = 0.0;
  for (size_t u = 0; u < 6; ++u) {
    Unit& unit = unit_[u];
    const double s_u = geo.unit_arc_m[u];
    const double d = std::abs(s_u - src.arc_m);
    double crossing = 1.0;
    for (size_t k = 0; k < geo.joint_arc_m.size(); ++k) {
      const double s_j = geo.joint_arc_m[k];
      if ((s_j - src.arc_m) * (s_j - s_u) < 0.0) crossing *= path.joint_transmission[k];
    }
    const double amp = src.peak_mps2 * std::exp(-d / path.attenuation_length_m) * crossing * p.unit_gain[u];
    unit.distance_m = d;
    unit.amplitude_mps2 = amp;
    // Mount: poles of s^2 + 2 zeta wn s + wn^2, numerator wn^2 + 2 zeta wn s.
    const double wn = 2.0 * kPi * path.mount_frequency_hz[u], z = path.mount_damping_ratio[u];
    const double wd = wn * std::sqrt(1.0 - z * z);
    unit.p1 = {-z * wn, wd};
    unit.p2 = {-z * wn, -wd};
    auto numerator = [&](std::complex<double> s) { return wn * wn + 2.0 * z * wn * s; };
    // Polarisation: the strike's direction plus a random part.
    Eigen::Vector3d r(rng.normal(), rng.normal(), rng.normal());
    unit.direction = (dir + p.polarisation_spread * r).normalized();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ().cross(unit.direction);
    if (axis.norm() < 0.1) axis = Eigen::Vector3d::UnitY();
    unit.axis = axis.normalized();
    unit.onset_s = 1e300;
    unit.end_s = src.t_s;
    for (size_t j = 0; j < n; ++j) {
      const double w = 2.0 * kPi * f[j];
      const double cp = flexural_phase_speed_mps(kappa_, f[j]);
      Component c;
      c.t_s = src.t_s + d / (2.0 * cp);
      const double decay = std::max(kPi * f[j] * path.loss_factor, 1.0 / p.max_ring_s);
      c.s0 = {-decay, w};
      const double phase = -w * d / (2.0 * cp);
      const std::complex<double> a = amp * weight[j] * std::polar(1.0, phase);
      // Response of G to the causal input Im(a e^{s0 tau}) u(tau):
      //   G(s0) e^{s0 tau} + sum_k N(p_k) / ((p_k - s0)(p_k - p_other)) e^{p_k tau}.
      const std::complex<double> G = numerator(c.s0) / ((c.s0 - unit.p1) * (c.s0 - unit.p2));
      c.c0 = a * G;
      c.c1 = a * numerator(unit.p1) / ((unit.p1 - c.s0) * (unit.p1 - unit.p2));
      c.c2 = a * numerator(unit.p2) / ((unit.p2 - c.s0) * (unit.p2 - unit.p1));
      c.rate_per_accel = 1.0 / cp;
      unit.onset_s = std::min(unit.onset_s, c.t_s);
      // Until the component and the mount's ringing are below 1e-4 m/s^2.
      constexpr double kFloor = 1e-4;
      const double size = std::abs(c.c0) + std::abs(c.c1) + std::abs(c.c2);
      const double slowest = std::min(decay, z * wn);
      c.end_s = c.t_s + (size > kFloor ? std::log(size / kFloor) / slowest : 0.0);
      unit.end_s = std::max(unit.end_s, c.end_s);
      longest = std::max(longest, c.end_s - src.t_s);
      // Mount terms relative to the strike time.
      c.c1 *= std::exp(-unit.p1 * (c.t_s - src.t_s));
      c.c2 *= std::exp(-unit.p2 * (c.t_s - src.t_s));
      unit.components.push_back(c);
    }
  }
  end_s_ = src.t_s + longest;
}

double ImpactWaves::arrival_s(int unit, double f_hz) const {
  return t0_s_ + unit_[static_cast<size_t>(unit - 1)].distance_m / flexural_group_speed_mps(kappa_, f_hz);
}

void ImpactWaves::at(int unit, double t_s, double& accel, double& rate) const {
  accel = 0.0;
  rate = 0.0;
  const Unit& u = unit_[static_cast<size_t>(unit - 1)];
  if (t_s <= u.onset_s || t_s > u.end_s) return;
  const std::complex<double> e1 = std::exp(u.p1 * (t_s - t0_s_));
  const std::complex<double> e2 = std::conj(e1);  // p2 = conj(p1)
  for (const Component& c : u.components) {
    const double tau = t_s - c.t_s;
    if (tau <= 0.0 || t_s > c.end_s) continue;
    const double y = std::imag(c.c0 * std::exp(c.s0 * tau) + c.c1 * e1 + c.c2 * e2);
    accel += y;
    rate += y * c.rate_per_accel;
  }
}

}  // namespace boomsense::sim
