// Hydraulic compliance of a joint: the oil column in the cylinder and hoses
// is a spring, so the joint follows its commanded trajectory q_c(t) through a
// lightly damped second-order system (Merritt, Hydraulic Control Systems,
// 1967: w_h = sqrt(4 beta A^2 / (V m)), damping ratio typically 0.05..0.2):
//   q'' + 2 zeta w q' + w^2 q = w^2 q_c + 2 zeta w q_c'.
// The error e = q - q_c then obeys e'' + 2 zeta w e' + w^2 e = -q_c''(t):
// a valve that closes abruptly (a short ramp, a large q_c'') makes the joint
// overshoot and shudder at w for a few periods. q_c'' of a JointTrack move is
// a half-sine bump per ramp, A sin(pi tau / r) on [0, r], so e is a sum of
// closed-form responses (partial fractions of 1 / ((s - i W)(s - p1)(s - p2))),
// exact and smooth (C2: e'' is continuous because q_c'' is). After its ramp
// a bump's forced terms cancel and only the free response remains, so the
// bumps already over are carried as one running sum of free responses
// (c_k = c_{k-1} e^{p (t0_k - t0_{k-1})} + F_k): an evaluation costs the
// same however long the programme.
#pragma once

#include <complex>
#include <vector>

#include "boomsense/sim/programme.hpp"

namespace boomsense::sim {

class JointCompliance {
 public:
  JointCompliance() = default;  // rigid: at() is 0
  // frequency_hz <= 0: rigid.
  JointCompliance(const JointTrack& track, double frequency_hz, double damping_ratio);

  // e(t) = q(t) - q_c(t), the joint's deviation from its commanded track.
  double at(double t_s) const;
  bool rigid() const { return bumps_.empty(); }

 private:
  struct Bump {
    double t0_s = 0.0, ramp_s = 0.0, accel = 0.0;  // q_c'' = accel sin(pi (t - t0) / ramp) on the ramp
    std::complex<double> w, a0, a1, a2;            // i pi / ramp, residues of the response to sin(W tau) u(tau)
    std::complex<double> free1, free2;             // sum of the free responses of bumps 0..k, at t0_k
  };
  double response(const Bump& b, double tau) const;  // to sin(W tau) u(tau)

  std::vector<Bump> bumps_;  // sorted by t0_s; they do not overlap (one joint's moves do not)
  std::complex<double> p1_, p2_;
};

}  // namespace boomsense::sim
