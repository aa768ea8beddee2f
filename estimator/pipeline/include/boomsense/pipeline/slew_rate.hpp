// The slew rate and the slew angle q1 from the gyro of the unit on the slew
// column (unit 5 by default, crane::CraneTopology): the part of the pipeline
// that the slew compensation and the live view's q1 come from.
//
//   rate_lp  += alpha (rate - rate_lp),  alpha = dt / (tau + dt)
//               (first-order low-pass, discretised for a variable step)
//   accel     = (rate_lp - rate_lp_prev) / dt      (slew acceleration)
//   q1       += (rate + rate_prev) / 2 dt          (trapezoid: relative to
//               the start, drifts with the gyro bias the filter leaves)
// A step longer than max_gap_s (the attitude filter's gap, whose bias
// estimate is then restarted too) or a non-positive step updates neither.
#pragma once

namespace boomsense::pipeline {

struct SlewRateParams {
  double tau_s = 0.02;      // low-pass of the rate before differentiating it [s]
  double max_gap_s = 0.5;   // a longer step is a gap (attitude::Params::max_gap_s) [s]
};

struct SlewRateState {
  bool started = false;
  double rate_radps = 0;     // the latest input
  double rate_lp_radps = 0;  // low-passed
  double accel_radps2 = 0;
  double q1_rad = 0;         // integrated since the first sample
  double last_t_s = 0;
};

class SlewRateEstimator {
 public:
  explicit SlewRateEstimator(SlewRateParams params = {}) : params_(params) {}

  // One sample: time on the cabin clock, the slew rate measured about the
  // slew axis (bias-corrected gyro of the slew unit).
  void update(double t_s, double rate_radps);

  bool started() const { return state_.started; }
  double rate_lp_radps() const { return state_.rate_lp_radps; }
  double accel_radps2() const { return state_.accel_radps2; }
  double q1_rad() const { return state_.q1_rad; }

  const SlewRateParams& params() const { return params_; }
  const SlewRateState& state() const { return state_; }
  void set_state(const SlewRateState& state) { state_ = state; }

 private:
  SlewRateParams params_;
  SlewRateState state_;
};

}  // namespace boomsense::pipeline
