// A pose calibration for the synthetic crane (synthetic_crane.hpp), fitted
// the way `calib pose` fits one: a drive through poses, run through the
// pipeline without a pose calibration, its gammas against the true joints.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "boomsense/pipeline/pipeline.hpp"
#include "boomsense/pose/joint_angles.hpp"
#include "synthetic_crane.hpp"

namespace boomsense::testing {

inline crane::JointState pose_deg(double q2, double q3, double q1 = 0.0) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  crane::JointState q;
  q.q1_rad = q1 * kDeg;
  q.q2_rad = q2 * kDeg;
  q.q3_rad = q3 * kDeg;
  q.q4_m = 2.5;
  return q;
}

// Holds each pose for `hold_s`, moving between them in `move_s` (smoothstep).
struct Poses {
  std::vector<crane::JointState> list;
  double hold_s = 4.0, move_s = 1.5;
  double duration_s() const { return static_cast<double>(list.size()) * (hold_s + move_s) - move_s; }
  // True in the second half of a hold: the filters have settled after the move.
  bool settled(double t) const {
    const double in = std::fmod(t, hold_s + move_s);
    return in > hold_s / 2 && in < hold_s;
  }
  crane::JointState operator()(double t) const {
    const double seg = hold_s + move_s;
    const auto i = static_cast<size_t>(std::clamp(std::floor(t / seg), 0.0, static_cast<double>(list.size() - 1)));
    const double in = (t - static_cast<double>(i) * seg - hold_s) / move_s;
    if (i + 1 >= list.size() || in <= 0) return list[i];
    const double w = in >= 1 ? 1.0 : in * in * (3 - 2 * in);
    crane::JointState q = list[i];
    q.q2_rad += w * (list[i + 1].q2_rad - list[i].q2_rad);
    q.q3_rad += w * (list[i + 1].q3_rad - list[i].q3_rad);
    return q;
  }
};

// The pose calibration fitted from a synthetic drive through the pipeline
// itself (no pose calibration yet: gammas only), against the true joints.
inline pose::PoseCalibration fit_calibration(const SyntheticCrane& crane) {
  pipeline::PipelineParams params;
  params.detect_impacts = false;
  pipeline::Pipeline pipe(crane.config, {}, std::nullopt, std::nullopt, params);
  const Poses truth{{pose_deg(10, -60), pose_deg(25, -40), pose_deg(0, -80)}};
  const double t0 = static_cast<double>(crane.epoch_us) * 1e-6;
  std::vector<pose::PoseSample> samples;
  pipe.on_angles = [&](const pipeline::AngleOutput& o) {
    pose::PoseSample s;
    s.t_s = o.t_s;
    s.gamma_rad = o.gamma_rad;
    s.valid = {false, false, true, true, true, true, false};
    const crane::JointState q = truth(o.t_s - t0);
    s.q2_ref_rad = q.q2_rad;
    s.q3_ref_rad = q.q3_rad;
    s.still = o.still && truth.settled(o.t_s - t0);
    samples.push_back(s);
  };
  // The true joints as the ECU's reference at 100 Hz, as calib pose feeds it
  // (the motion compensation needs the pose while none is calibrated).
  double next_ref_s = t0;
  for (const auto& r : crane.rows(truth.duration_s(), std::cref(truth))) {
    const double t = static_cast<double>(r.recv_time_us) * 1e-6;
    for (; next_ref_s <= t; next_ref_s += 0.01) pipe.push_reference({next_ref_s, truth(next_ref_s - t0)});
    pipe.push(r);
  }
  pipe.finish();
  return pose::fit_pose_calibration(samples, pose::PoseFitMethod::kRobust);
}

// The same, fitted once per test program for the default SyntheticCrane
// (the drive at 250 Hz: the fit needs rests, not rate, and the sanitizer
// build runs it in a few seconds).
inline pose::PoseCalibration calibrate(const SyntheticCrane&) {
  static const pose::PoseCalibration cal = [] {
    SyntheticCrane drive;
    drive.rate_hz = 250.0;
    return fit_calibration(drive);
  }();
  return cal;
}

}  // namespace boomsense::testing
