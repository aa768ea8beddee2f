// DCM-based attitude EKF after H. Hyyti and A. Visala, "A DCM Based Attitude
// Estimation Algorithm for Low-Cost MEMS IMUs", Int. J. Navigation and
// Observation 2015, article 503814 (design document section 4.2).
//
// State: the bottom row c3 of the rotation matrix (sensor -> earth), which is
// the up direction expressed in the sensor frame, and the three gyroscope
// biases. The gyroscope drives the prediction, the accelerometer is the
// measurement, with a covariance that grows with the transient
// (non-gravitational) acceleration.
//
// Two variants share the class:
//  - Variant::kPaper: the paper's filter (first-order prediction, measurement
//    covariance r_acc + r_a * |a - g c3|), its variances converted to
//    rate-independent form.
//  - Variant::kImproved: exact rotation of c3 over the step, the
//    accelerometer low-passed (second-order Butterworth) in a gyro-integrated
//    frame before it is used, the raw sample as a second weak measurement,
//    rest detection with a direct bias measurement at rest, a measurement
//    covariance that grows with the transient acceleration, and a model of
//    what clipped samples hide (saturation model, Params).
//    docs/attitude.md explains each change and its effect on BROAD.
//
// Purely reactive: samples and their times go in, time is an argument, no
// clock is read, nothing is allocated after construction.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string_view>

#include "boomsense/attitude/saturation_model.hpp"

namespace boomsense::attitude {

enum class Variant : std::uint8_t { kPaper, kImproved };

std::string_view to_string(Variant variant);
// Parses "paper" or "improved"; returns false for anything else.
bool parse_variant(std::string_view text, Variant& variant);

// Every parameter is independent of the sample rate: variances grow per
// second (Q = q dt per step), measurement variances are given as a density
// ((m/s^2)^2 * s, the variance a 1 s average would have; R = r / dt per
// sample) and time constants are in seconds.
struct Params {
  Variant variant = Variant::kImproved;

  // Magnitude of gravity (m/s^2), the same g as INTERFACES.md section 1.
  double gravity_mps2 = 9.81;

  // Random-walk variance of each c3 component per second (1/s); stands for
  // gyroscope noise and model error.
  double dcm_process_var_per_s = 1e-4;
  // Random-walk variance of each gyroscope bias per second ((rad/s)^2/s).
  double bias_process_var_radps2_per_s = 1e-8;
  // Initial variances of c3 (unitless) and of the biases ((rad/s)^2).
  double initial_dcm_var = 1.0;
  double initial_bias_var_radps2 = 0.1 * 0.1;

  // Measurement covariance density. Paper variant (Hyyti & Visala's R, per
  // sample, divided by dt): R = (accel_var + accel_var_gain * |a - g c3|) / dt;
  // accel_var in (m/s^2)^2*s, accel_var_gain in (m/s^2)*s. The improved
  // variant's R is below.
  double accel_var_mps2sq_s = 1e-5;
  double accel_var_gain_mps2_s = 1.0;  // paper variant only

  // Improved variant only --------------------------------------------------
  // R grows with the square of the transient acceleration left in the
  // low-passed reading (relative to this reference, m/s^2):
  // R = accel_var / dt * (1 + (|z - g c3| / transient_ref)^2).
  double transient_ref_mps2 = 0.3;
  // Time constant (s) of the second-order low-pass (damping
  // accel_lowpass_damping; 0.7071 is Butterworth) applied to the accelerometer
  // in the gyro-integrated frame; natural frequency sqrt(2)/tau rad/s, i.e. a
  // cut-off of sqrt(2)/(2 pi tau) Hz as in VQF. 0 disables the low-pass.
  double accel_lowpass_tau_s = 3.0;
  double accel_lowpass_damping = 0.7071;
  // Density of a second, weak measurement with the raw (not low-passed)
  // sample ((m/s^2)^2 * s), its R growing with the transient like the first;
  // it lets the bias states see drift without the low-pass lag. 0 disables.
  double raw_accel_var_mps2sq_s = 3e-5;
  // Rest detection: the unit is at rest when, for rest_min_s, the gyroscope
  // stays within rest_gyro_radps and the accelerometer within rest_accel_mps2
  // of their low-passed values (time constant rest_filter_tau_s).
  double rest_gyro_radps = 2.0 * 0.017453292519943295;
  double rest_accel_mps2 = 0.5;
  double rest_min_s = 1.5;
  double rest_filter_tau_s = 0.5;
  // Variance of the direct bias measurement at rest ((rad/s)^2 * s density).
  double rest_bias_var_radps2_s = 1e-4;

  // Both variants -----------------------------------------------------------
  // A step longer than this (s) is a gap: c3 is re-initialised from the
  // accelerometer and its covariance reset; the bias is kept.
  double max_gap_s = 0.5;
  // An axis at or beyond these magnitudes is clipped (MPU-6050 at +-8 g and
  // +-500 deg/s, less 2 %). Paper variant: a clipped accelerometer sample
  // gives no correction, a clipped gyroscope adds the step's whole rotation
  // angle^2 to the c3 variance. Improved variant: the saturation model below
  // (docs/attitude.md, "Saturation").
  double accel_saturation_mps2 = 0.98 * 8.0 * 9.81;
  double gyro_saturation_radps = 0.98 * 500.0 * 0.017453292519943295;

  // Improved variant's saturation model ------------------------------------
  // A clipped episode of one axis hides the area between the true signal and
  // the clip level, with the clip's sign (a rotation angle for the
  // gyroscope, a velocity change for the accelerometer); the other axes are
  // exact. Clipped samples are used at their clip level. The hidden area is
  // estimated by a cubic through the crossings into and out of the clip with
  // the slopes measured there, and put back one sample after the episode:
  // the gyroscope's as a rotation of c3 and of the low-pass frame, the
  // accelerometer's as an impulse into the low-pass. Its uncertainty, with
  // standard deviation clip_rel_sd * |estimate| (dimensionless), is carried
  // in the c3 covariance and in a covariance of the low-pass error that adds
  // to the low-passed measurement's R while the low-pass forgets it.
  double clip_rel_sd = 0.5;
};

// The paper's published defaults (Hyyti's reference implementation: q_dcm2 =
// 0.1^2, q_gyro_bias2 = 0.0001^2, both multiplied by dt^2; r_acc2 = 0.5^2,
// r_a2 = 10^2 per sample), converted to the rate-independent form above at a
// 100 Hz reference rate (variance per second = per-step variance / 0.01 s;
// density = per-sample variance * 0.01 s). Variant::kPaper.
Params paper_params();
// The defaults of Params{} (Variant::kImproved).
Params improved_params();

using Vector3 = Eigen::Vector3d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// Everything that evolves. A caller may save and restore it (state() and
// set_state()) but should not edit it.
struct State {
  bool initialised = false;
  double t_last_s = 0.0;
  Vector3 up = Vector3::UnitZ();  // c3, unit vector, sensor frame
  Vector3 gyro_bias_radps = Vector3::Zero();
  Matrix6 covariance = Matrix6::Zero();  // order: c3 (3), bias (3)

  // Improved variant: orientation of the gyro-integrated frame relative to
  // the sensor (rotation matrix, sensor -> that frame), the accelerometer
  // low-passed in it, and the rest detector.
  Eigen::Matrix3d R_lp_sensor = Eigen::Matrix3d::Identity();
  Vector3 accel_lp_mps2 = Vector3::Zero();       // low-pass output, gyro-integrated frame
  Vector3 accel_lp_rate_mps3 = Vector3::Zero();  // its derivative
  Vector3 rest_gyro_lp_radps = Vector3::Zero();
  Vector3 rest_accel_lp_mps2 = Vector3::Zero();
  double rest_time_s = 0.0;

  // Improved variant, saturation model (saturation_model.hpp): the clip
  // trackers, and the error clipped samples left in the low-pass.
  SaturationState saturation;
  LowpassError lp_error;

  // Counters since construction.
  std::uint64_t samples = 0;
  std::uint64_t rejected_non_finite = 0;
  std::uint64_t rejected_time = 0;
  std::uint64_t accel_saturated = 0;
  std::uint64_t gyro_saturated = 0;
  std::uint64_t restarts = 0;
};

enum class Status : std::uint8_t {
  kOk,                 // predicted and corrected
  kInitialised,        // first sample: c3 set from the accelerometer
  kRestarted,          // gap longer than max_gap_s: c3 re-initialised
  kAccelSaturated,     // accelerometer clipped (paper: predicted only; improved: see Params)
  kGyroSaturated,      // gyroscope clipped (paper: c3 variance inflated; improved: see Params)
  kRejectedNonFinite,  // NaN or infinite input: sample ignored
  kRejectedTime,       // time not after the previous sample: sample ignored
};
std::string_view to_string(Status status);

struct Output {
  Status status = Status::kOk;
  bool at_rest = false;
  Vector3 up = Vector3::UnitZ();  // unit, sensor frame, away from the Earth
  Vector3 gyro_bias_radps = Vector3::Zero();
  // a_meas - g * up (m/s^2), sensor frame; zero for a rejected sample.
  Vector3 transient_accel_mps2 = Vector3::Zero();
  // The accelerometer reading the correction used (m/s^2, sensor frame): the
  // raw sample for the paper variant, the low-passed one for the improved.
  Vector3 accel_used_mps2 = Vector3::Zero();
};

class DcmEkf {
 public:
  explicit DcmEkf(const Params& params = Params{});

  // One sample: t_s strictly increasing (irregular steps are fine),
  // gyro_radps and accel_mps2 in the sensor frame. Never throws.
  Output update(double t_s, const Vector3& gyro_radps, const Vector3& accel_mps2);

  const Params& params() const { return params_; }
  const State& state() const { return state_; }
  void set_state(const State& state) { state_ = state; }
  // Back to the state of a new filter (counters included).
  void reset();

 private:
  void initialise(double t_s, const Vector3& gyro_radps, const Vector3& accel_mps2, bool keep_bias);
  void predict(double dt_s, const Vector3& omega_radps, const Eigen::Matrix3d& step_rotation);
  void correct(const Vector3& z_mps2, double r_var_mps2sq, const Eigen::Matrix3d* extra_var_mps2sq = nullptr);
  void update_rest(double dt_s, const Vector3& gyro_radps, const Vector3& accel_mps2, bool clipped);
  void normalise();
  void apply_missed_rotation(const Vector3& angle_rad, const Eigen::Matrix3d& angle_cov_rad2);

  Params params_;
  State state_;
};

}  // namespace boomsense::attitude
