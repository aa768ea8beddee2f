// Each unit's gyroscope against the joints it turns with, fitted from the
// calibration drive and the ECU's reference.
//
// Why: a still-pose calibration (calib imu) cannot see a gyroscope's gain
// (nothing turns), and the MPU-6050's sensitivity is only within +-3 % with
// +-2 % cross-axis coupling (datasheet, PS-MPU-6000A 6.1). On a boom a 2 %
// gain error turns a 30 deg lift into 0.6 deg of predicted tilt that the
// accelerometer's 1 s low-pass then has to pull back, which is most of the
// error the filter shows during and after motions. And the clamps are not
// square: the joint's axis in the sensor frame is not Table 2's (several
// degrees on a real crane), which shifts the in-plane angle once the chassis
// leans across the boom.
//
// Model (unit frame, per unit): over each window of the drive (a fraction
// of a second),
//   integral of w_measured = u_joint * dq_joint
//                          + u_slew * dq_slew cos(theta - theta0) + u_side * dq_slew sin(theta - theta0)
//                          + b * T + noise
// where dq_joint is how far the joint the unit rides on turned (q2 for unit
// 4, q2 + q3 for units 2 and 3: the lift and transfer axes are parallel,
// Table 1 alpha3 = 0; none for unit 5), dq_slew how far the slew turned,
// theta the joint's angle in the window (q2, or q2 + q3), all from the ECU
// (its latency fitted), T the window and b the gyro's residual bias. The
// slew turns the unit about the vertical, and the vertical, seen from a unit
// that pitches with its joint, turns about the joint's axis by -theta: at
// theta0 it is z, at theta it is z cos(theta - theta0) - (a x z) sin(theta -
// theta0). A fit with one fixed slew direction averages that turning
// direction and comes out short by the mean cosine (0.91 for a drive that
// pitches the unit +-25 deg while it slews; a simulated crane, issue 22).
// theta0 is the drive's slew-weighted mean angle, so u_slew is the slew axis
// at the pose the drive slewed in; u_side is fitted only when the drive
// slewed at angles 2 deg or more apart (else its regressor is nothing but a
// copy of the first).
// Increments, not rates: the ECU's noise and quantisation
// would, differentiated, bias a regression on rates towards zero gain
// (errors in the regressor), while over a window its noise stays that of two
// readings and the motion grows. Linear least squares gives the 3-vectors
// u_joint and u_slew: their
// directions are the joint's and the slew's axes as this gyro sees them,
// their lengths the gyro's gain about them. The correction C maps u_joint
// to its unit vector a, u_slew to the unit vector z orthogonalised against a
// (the two axes are perpendicular on the crane), and -u_side to a x z when
// the drive pitched the unit far enough while slewing to know it within
// 0.5 % (else it leaves that direction as it is: nothing else turns the unit
// about it). The joint
// axis a replaces Table 2's for the unit's in-plane angle (joint_angles.hpp).
#pragma once

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>

namespace boomsense::pose {

struct UnitGyroCalibration {
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();  // w_true = C w_measured
  std::optional<Eigen::Vector3d> joint_axis;                 // unit vector, sensor frame (units 2-4)
  Eigen::Vector3d slew_axis = Eigen::Vector3d::UnitZ();      // unit vector, sensor frame
  double joint_gain = 1.0, slew_gain = 1.0;                  // |u_joint|, |u_slew|
  double residual_radps = 0;                                 // RMS of the fit
  double joint_travel_rad = 0, slew_travel_rad = 0;          // how much each rate moved in the drive (excitation)
  size_t samples = 0;
  // A check that needs no model of the slew: the joint's axis from the
  // windows in which the slew did not turn, and how far the fit's is from
  // it (deg); none when those windows turned the joint too little.
  std::optional<double> slew_free_axis_deg;
  size_t slew_free_windows = 0;
};

// Accumulates one unit's samples over a drive (normal equations only; no
// sample is kept) and fits UnitGyroCalibration.
class GyroAxisFit {
 public:
  struct Params {
    double min_travel_rad = 0.35;           // ~20 deg of a joint's motion to fit its axis
    double min_gain = 0.9, max_gain = 1.1;  // the MPU-6050's +-3 % sensitivity with room: beyond, the fit is wrong
    double max_axis_skew_deg = 10.0;        // the joint and slew axes are perpendicular on the crane
    double min_side_spread_rad = 0.035;     // the slew-weighted RMS of theta - theta0 that fits u_side
    double max_side_sigma = 0.005;          // u_side's standard error that lets it set the gain about a x z
  };
  // slew_free_rad: a window's slew turn below which it counts as slew-free
  // (0.03 deg: the ECU's resolution, 1e-4 rad, five times).
  explicit GyroAxisFit(bool rides_joint, double slew_free_rad = 0.0005)
      : rides_joint_(rides_joint), slew_free_rad_(slew_free_rad) {}
  // One window: the gyro's integral (calibrated rates, sensor frame), the
  // joint's and the slew's turn from the ECU over the same window, the
  // joint's angle in it (ignored for a unit that rides no joint), its length.
  void add(const Eigen::Vector3d& gyro_integral_rad, double joint_turn_rad, double slew_turn_rad,
           double joint_angle_rad, double window_s);
  // nullopt when the drive moved neither joint enough.
  std::optional<UnitGyroCalibration> fit(const Params& params, std::string& why_not) const;

 private:
  bool rides_joint_;
  double slew_free_rad_;
  using Matrix4d = Eigen::Matrix<double, 4, 4>;
  using Matrix43d = Eigen::Matrix<double, 4, 3>;
  // Regressors [dq_joint, dq_slew cos theta, dq_slew sin theta, T]: theta0
  // is chosen at fit time, by rotating the middle two.
  Matrix4d ata_ = Matrix4d::Zero();
  Matrix43d atb_ = Matrix43d::Zero();  // columns: x, y, z of w
  Eigen::Vector3d btb_ = Eigen::Vector3d::Zero();
  double joint_travel_ = 0, slew_travel_ = 0, window_s_ = 0;
  Eigen::Vector2d slew_direction_sum_ = Eigen::Vector2d::Zero();  // sum |dq_slew| (cos theta, sin theta)
  // The slew-free windows' normal equations, regressors [dq_joint, T].
  Eigen::Matrix2d still_ata_ = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 2, 3> still_atb_ = Eigen::Matrix<double, 2, 3>::Zero();
  double still_joint_travel_ = 0;
  size_t still_n_ = 0;
  size_t n_ = 0;
};

}  // namespace boomsense::pose
