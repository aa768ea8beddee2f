// A joint's rate from a unit's gyro about the joint's axis: the part of the
// pipeline that the motion compensation and the live view's q1 come from.
// Three run: the slew (the slew unit, unit 5, about the slew axis), the lift
// (unit 4 about the lift axis) and the transfer (unit 3 about the same axis,
// less the lift; Table 1's alpha3 = 0 makes the two axes parallel).
//
//   rate_lp  += alpha (rate - rate_lp),           alpha = dt / (tau + dt)
//               (first-order low-pass, discretised for a variable step)
//   accel    += alpha ((rate_lp - rate_lp_prev) / dt - accel)
//               (its derivative, low-passed the same: the bare difference
//               of 1 ms steps carries the gyro's noise over tau, several
//               deg/s^2 and ~0.7 m/s^2 at 5 m)
//   angle    += (rate + rate_prev) / 2 dt         (trapezoid: relative to
//               the start, drifts with the gyro bias the filter leaves)
// A step longer than max_gap_s (the attitude filter's gap, whose bias
// estimate is then restarted too) or a non-positive step updates none of them.
#pragma once

namespace boomsense::pipeline {

struct JointRateParams {
  double tau_s = 0.02;     // low-pass of the rate and of its derivative [s]
  double max_gap_s = 0.5;  // a longer step is a gap (attitude::Params::max_gap_s) [s]
};

struct JointRateState {
  bool started = false;
  double rate_radps = 0;     // the latest input
  double rate_lp_radps = 0;  // low-passed
  double accel_radps2 = 0;
  double angle_rad = 0;  // integrated since the first sample
  double last_t_s = 0;
};

class JointRateEstimator {
 public:
  explicit JointRateEstimator(JointRateParams params = {}) : params_(params) {}

  // One sample: time on the cabin clock, the joint's rate measured about its
  // axis (bias-corrected gyro).
  void update(double t_s, double rate_radps);

  bool started() const { return state_.started; }
  double rate_lp_radps() const { return state_.rate_lp_radps; }
  double accel_radps2() const { return state_.accel_radps2; }
  double angle_rad() const { return state_.angle_rad; }

  const JointRateParams& params() const { return params_; }
  const JointRateState& state() const { return state_; }
  void set_state(const JointRateState& state) { state_ = state; }

 private:
  JointRateParams params_;
  JointRateState state_;
};

}  // namespace boomsense::pipeline
