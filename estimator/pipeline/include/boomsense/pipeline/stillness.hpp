// Whether a unit is at rest, independent of the attitude filter variant:
// the larger of its angular rate and its transient acceleration, each
// relative to its limit, low-passed over tau_s; at rest below 1.
//   m      = max(|gyro - bias| / rate_limit, |transient| / transient_limit)
//   m_lp  += a (m - m_lp),  a = min(dt / tau, 1)
// Used for the robust pose fit (still samples only) and the live status.
#pragma once

namespace boomsense::pipeline {

struct StillnessParams {
  double rate_radps = 0.5 * 3.14159265358979323846 / 180.0;  // 0.5 deg/s [rad/s]
  double transient_mps2 = 0.15;                              // [m/s^2]
  double tau_s = 0.5;                                        // low-pass [s]
};

struct StillnessState {
  bool started = false;
  double motion_lp = 0;  // low-passed m (dimensionless)
  double last_t_s = 0;
};

class StillnessDetector {
 public:
  explicit StillnessDetector(StillnessParams params = {}) : params_(params) {}

  // Returns whether the unit is at rest after this sample.
  bool update(double t_s, double rate_radps, double transient_mps2);
  bool at_rest() const { return state_.motion_lp < 1.0; }

  const StillnessParams& params() const { return params_; }
  const StillnessState& state() const { return state_; }
  void set_state(const StillnessState& state) { state_ = state; }

 private:
  StillnessParams params_;
  StillnessState state_;
};

}  // namespace boomsense::pipeline
