#include "boomsense/pipeline/stillness.hpp"

#include <algorithm>

namespace boomsense::pipeline {

bool StillnessDetector::update(double t_s, double rate_radps, double transient_mps2) {
  StillnessState& s = state_;
  const double motion = std::max(rate_radps / params_.rate_radps, transient_mps2 / params_.transient_mps2);
  const double dt = s.started ? t_s - s.last_t_s : 0.0;
  s.started = true;
  s.last_t_s = t_s;
  const double a = std::clamp(dt / params_.tau_s, 0.0, 1.0);
  s.motion_lp = dt > 0 ? s.motion_lp + a * (motion - s.motion_lp) : motion;
  return at_rest();
}

}  // namespace boomsense::pipeline
