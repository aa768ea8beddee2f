#include "boomsense/pipeline/joint_rate.hpp"

namespace boomsense::pipeline {

void JointRateEstimator::update(double t_s, double rate_radps) {
  JointRateState& s = state_;
  if (s.started) {
    const double dt = t_s - s.last_t_s;
    if (dt > 0 && dt < params_.max_gap_s) {
      const double alpha = dt / (params_.tau_s + dt);
      const double lp_prev = s.rate_lp_radps;
      s.rate_lp_radps += alpha * (rate_radps - s.rate_lp_radps);
      s.accel_radps2 += alpha * ((s.rate_lp_radps - lp_prev) / dt - s.accel_radps2);
      s.angle_rad += 0.5 * (rate_radps + s.rate_radps) * dt;
    }
  } else {
    s.rate_lp_radps = rate_radps;
    s.started = true;
  }
  s.rate_radps = rate_radps;
  s.last_t_s = t_s;
}

}  // namespace boomsense::pipeline
