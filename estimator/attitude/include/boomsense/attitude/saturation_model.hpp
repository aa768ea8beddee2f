// The improved attitude filter's saturation model (docs/attitude.md,
// "Saturation"), a part beside the filter: it follows each axis of both
// sensors through clipped episodes and says, one sample after an episode
// ends, what the clip hid (a rotation for the gyroscope, a velocity change
// for the accelerometer) with its uncertainty. The filter puts that back
// (DcmEkf: c3 and the low-pass frame rotated, an impulse into the
// accelerometer low-pass) and carries the uncertainty in LowpassError.
//
// Per axis, inside an episode the true signal is beyond the level, with the
// clip's sign. The crossings into and out of the clip are placed by
// extrapolating the last sample before and the first sample after it with
// their slopes s_in, s_out (towards the clip, >= 0), and the hidden part is
// taken as the cubic through both crossings with those slopes,
// x(u) = u (T - u) (a + b u), whose area is (s_in + s_out) T^2 / 12, with
// the variance (rel_sd * area)^2.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace boomsense::attitude {

// One axis of one sensor followed through a clipped episode: the estimated
// crossing into the clip, and the exit, which waits one sample for its slope.
struct ClipTrack {
  std::int8_t sign = 0;       // +1 / -1 while clipped, else 0
  std::int8_t exit_sign = 0;  // the finished episode's sign while its exit slope is pending, else 0
  double level = 0.0;         // |reading| while clipped (the clip level)
  double t_in_s = 0.0;        // estimated time the true signal crossed the level
  double slope_in = 0.0;      // its slope there, towards the clip (>= 0, units/s)
  double t_exit_s = 0.0;      // time of the first sample back inside the range
  double dt_exit_s = 0.0;     // the step that led to it
  double d_out = 0.0;         // level - |that sample|
};

// A gyroscope axis' clip tracker, with the low-pass frame at the crossing
// into the clip (the hidden rotation happened about the axis as it was then).
struct GyroClipTrack {
  ClipTrack clip;
  Eigen::Matrix3d R_lp_sensor_in = Eigen::Matrix3d::Identity();
};

struct SaturationParams {
  double accel_saturation_mps2 = 0;  // a sample at or beyond this on an axis is clipped [m/s^2]
  double gyro_saturation_radps = 0;  // [rad/s]
  double clip_rel_sd = 0.5;          // standard deviation of a hidden area over the area
};

struct SaturationState {
  bool tracking = false;  // some tracker is inside an episode or its exit
  std::array<GyroClipTrack, 3> gyro_clip{};
  std::array<ClipTrack, 3> accel_clip{};
  // The two samples before this one and the step between them (their slope
  // is the one into a clip).
  Eigen::Vector3d gyro_prev_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_prev2_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_prev_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_prev2_mps2 = Eigen::Vector3d::Zero();
  double dt_prev_s = 0.0;
};

// What the episodes that finished with a sample hid.
struct ClipLosses {
  // The gyroscope's: a rotation vector in today's sensor frame (about each
  // axis as it was half-way through its episode) and its covariance [rad^2].
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation_cov_rad2 = Eigen::Matrix3d::Zero();
  // The accelerometer's, per sensor axis: the area [m/s] and its variance.
  Eigen::Vector3d accel_area_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_area_var = Eigen::Vector3d::Zero();
};

// One sample (after the filter's prediction) while some axis is at its
// clip level or an episode is open or its exit pending (state.tracking):
// t_s, the step dt_s from the previous one, the raw readings, and
// R_lp_sensor, the low-pass frame (sensor -> that frame) after the step.
ClipLosses track_clips(SaturationState& state, const SaturationParams& params, double t_s, double dt_s,
                       const Eigen::Vector3d& gyro_radps, const Eigen::Vector3d& accel_mps2,
                       const Eigen::Matrix3d& R_lp_sensor);

// Every sample, clipped or not, after track_clips: kept for the next slopes.
inline void keep_previous_sample(SaturationState& state, const Eigen::Vector3d& gyro_radps,
                                 const Eigen::Vector3d& accel_mps2, double dt_s) {
  state.gyro_prev2_radps = state.gyro_prev_radps;
  state.gyro_prev_radps = gyro_radps;
  state.accel_prev2_mps2 = state.accel_prev_mps2;
  state.accel_prev_mps2 = accel_mps2;
  state.dt_prev_s = dt_s;
}

// The error clipped samples left in the accelerometer low-pass (its output
// in m/s^2 and its derivative in m/s^3, low-pass frame): a covariance that
// adds to the low-passed measurement's R while the low-pass forgets it.
struct LowpassError {
  bool active = false;                                 // the three below are not zero
  Eigen::Matrix3d var = Eigen::Matrix3d::Zero();       // (m/s^2)^2
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();       // (m/s^2)(m/s^3)
  Eigen::Matrix3d rate_var = Eigen::Matrix3d::Zero();  // (m/s^3)^2
};

// One step dt_s of the low-pass (natural frequency w rad/s, damping zeta,
// time constant tau_s) for an active error: it evolves as the filter's
// homogeneous part, and is dropped once it (and what its rate would still
// add over a time constant) is below negligible_var, in (m/s^2)^2.
void propagate_lowpass_error(LowpassError& error, double w, double zeta, double dt_s, double tau_s,
                             double negligible_var);

}  // namespace boomsense::attitude
