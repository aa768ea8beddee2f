// Structure-borne flexural waves from a strike (or a knock) and what each
// unit's accelerometer and gyroscope see of them.
//
// Dispersion (Euler-Bernoulli beam; Cremer, Heckl, Petersson, Structure-Borne
// Sound, ch. 3): a bending wave of angular frequency w travels at the phase
// speed c_p = kappa sqrt(w), kappa = (EI / (rho A))^(1/4), and its energy at
// the group speed c_g = 2 c_p, so high frequencies arrive first and the
// waveform spreads with distance. The strike's force is a half-sine pulse of
// contact time T (spectrum |cos(pi f T) / (1 - (2 f T)^2)|); the acceleration
// of a point-driven beam grows as f^0.5 per relative band. The field is a sum
// of N log-spaced components; component j reaches a unit at distance d at
//   t_j = t0 + d / c_g(f_j)
// as a causal damped sine A_j e^{-a_j tau} sin(w_j tau + phi_j) (tau = t - t_j),
// phi_j = -w_j d / (2 c_p) (the carrier's phase lags the envelope), a_j =
// max(pi f_j eta, 1 / max_ring) (loss factor eta), and
//   A_j = peak W_j e^{-d / L} prod(joints crossed) gain_unit.
// Each unit's package rings on its clamp: the base motion passes through a
// second-order mount (absolute acceleration of a mass on a spring,
// G(s) = (wn^2 + 2 zeta wn s) / (s^2 + 2 zeta wn s + wn^2)), in closed form
// by partial fractions, so the waveform differs from unit to unit and is
// exactly zero before the first component's arrival. The rotation rate of a
// flexural wave is its slope's rate, a / c_p per component. The motion is
// along the strike direction plus a per-unit random part (mode conversion at
// joints).
#pragma once

#include <array>
#include <complex>
#include <vector>

#include <Eigen/Core>

#include "boomsense/sim/crane_instance.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/rng.hpp"

namespace boomsense::sim {

double flexural_phase_speed_mps(double kappa_m_per_sqrt_s, double frequency_hz);
double flexural_group_speed_mps(double kappa_m_per_sqrt_s, double frequency_hz);
// Amplitude of the half-sine pulse's spectrum, 1 at f = 0.
double half_sine_spectrum(double frequency_hz, double contact_s);

struct WaveSource {
  double t_s = 0.0;
  double arc_m = 0.0;        // along the centre line from unit 1 (may lie beyond unit 6: the chassis)
  double peak_mps2 = 10.0;   // strength at the source
  double contact_s = 0.002;  // contact (or rise) time of the force
  Eigen::Vector3d direction_base{0, 1, 0};
};

// Where waves cross a joint along the centre line (arc lengths, m).
struct WaveGeometry {
  std::array<double, 6> unit_arc_m{};
  std::array<double, 5> joint_arc_m{};  // indexed by WaveJoint
};

class ImpactWaves {
 public:
  ImpactWaves(const WaveSource& source, const WavePath& path, const WaveParams& params, const WaveGeometry& geometry,
              Rng& rng);

  // Vibration at unit 1..6 and true time t: acceleration along direction(unit)
  // (m/s^2) and rotation rate about axis(unit) (rad/s), base frame.
  void at(int unit, double t_s, double& accel_mps2, double& rate_radps) const;
  const Eigen::Vector3d& direction(int unit) const { return unit_[static_cast<size_t>(unit - 1)].direction; }
  const Eigen::Vector3d& axis(int unit) const { return unit_[static_cast<size_t>(unit - 1)].axis; }
  // First arrival (the fastest component) and the last time with a signal
  // above 1e-4 m/s^2 (a twentieth of an LSB), at a unit and at any unit.
  double onset_s(int unit) const { return unit_[static_cast<size_t>(unit - 1)].onset_s; }
  double end_s(int unit) const { return unit_[static_cast<size_t>(unit - 1)].end_s; }
  double end_s() const { return end_s_; }
  double amplitude_mps2(int unit) const { return unit_[static_cast<size_t>(unit - 1)].amplitude_mps2; }
  double distance_m(int unit) const { return unit_[static_cast<size_t>(unit - 1)].distance_m; }
  // Arrival time of component frequency f at `unit` (for tests).
  double arrival_s(int unit, double frequency_hz) const;

 private:
  struct Component {
    double t_s = 0.0;         // arrival
    double end_s = 0.0;       // below 1e-4 m/s^2 from here on
    std::complex<double> s0;  // -a + i w
    // response = Im(c0 e^{s0 tau} + c1 e^{p1 tau} + c2 e^{p2 tau}), tau = t - t_s;
    // the mount's terms are kept relative to the strike (c1 e^{-p1 (t_s - t0)})
    // so that one exponential per unit serves every component.
    std::complex<double> c0, c1, c2;
    double rate_per_accel = 0.0;  // 1 / c_p
  };
  struct Unit {
    std::vector<Component> components;
    std::complex<double> p1, p2;  // mount poles
    Eigen::Vector3d direction, axis;
    double onset_s = 0.0, end_s = 0.0, amplitude_mps2 = 0.0, distance_m = 0.0;
  };
  std::array<Unit, 6> unit_;
  double t0_s_ = 0.0, kappa_ = 15.0, end_s_ = 0.0;
};

}  // namespace boomsense::sim
