// Joint angles from the units' gravity directions, design document section
// 4.3 (equations 5, 6, 8, 9), with the in-plane axes derived from the DH chain.
//
// gamma_k is the angle of the gravity (up) direction measured by unit k in
// the plane perpendicular to the lift/transfer joint axes. Rotating a unit by
// +dq about that axis lowers its gamma by dq, so with unit 5 (on the slew
// column) cancelling the tractor's lean:
//   q2 = beta2 - gamma4 + gamma5                        (eq. 8)
//   q3 = beta3 - gamma3 + gamma5 - q2                   (eq. 9)
// and the calibration values are the mean differences over a motion drive
// with the ECU reference:
//   beta2 = mean(gamma4 - gamma5 + q2),  beta3 = mean(gamma3 - gamma5 + q2 + q3)   (eqs. 5, 6)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/crane/kinematics.hpp"
#include "boomsense/pose/accel_correction.hpp"
#include "boomsense/pose/gyro_axes.hpp"
#include "boomsense/pose/pose_model.hpp"

namespace boomsense::pose {

// The lift/transfer joint axis as unit k sees it, and two unit vectors
// spanning the plane perpendicular to it (e2 = axis x e1).
struct PlaneAxes {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX();
  Eigen::Vector3d e2 = Eigen::Vector3d::UnitY();
};

// Units 2..5. The axis is constant in the unit frame for any joint state
// (units 2-4 ride on the lift/transfer links, unit 5 turns with the slew
// only); throws std::out_of_range for other units.
PlaneAxes plane_axes(const crane::Kinematics& kinematics, int unit);
// The same for a joint axis measured in the unit frame (gyro_axes.hpp); e1
// is taken as close as possible to `nominal`'s, so gamma keeps its meaning.
PlaneAxes plane_axes_about(const Eigen::Vector3d& axis, const PlaneAxes& nominal);

// gamma (rad) of an up vector in the unit frame.
double gravity_angle(const PlaneAxes& axes, const Eigen::Vector3d& up_unit);

// Wraps to (-pi, pi].
double wrap_angle(double rad);

// One instant of a calibration drive: gammas of units 2..5 (index = unit)
// and the ECU reference.
struct PoseSample {
  double t_s = 0;
  std::array<double, 7> gamma_rad{};  // [2..5] used
  std::array<bool, 7> valid{};
  double q2_ref_rad = 0, q3_ref_rad = 0;
  bool still = false;  // no joint moving, no transient (for the robust fit)
};

enum class PoseFitMethod { kDesignDocument, kRobust };

// The poses and motions the calibration drive showed (issue 22): an
// estimate outside them is an extrapolation of what was fitted.
struct CalibratedEnvelope {
  bool known = false;
  double q2_min_rad = 0, q2_max_rad = 0;
  double q3_min_rad = 0, q3_max_rad = 0;
  double slew_rate_max_radps = 0;  // the fastest slew the drive held steady
  double margin_rad = 3.0 * 3.14159265358979323846 / 180.0;  // how far beyond still counts as inside
};

// Which of the joint angles an estimate extrapolates (outside the envelope,
// or slewing faster than the drive did, by 20 %).
struct EnvelopeCheck {
  bool q2 = false, q3 = false;
};
EnvelopeCheck check_envelope(const CalibratedEnvelope& env, double q2_rad, double q3_rad, double slew_rate_radps);

struct PoseCalibration {
  int version = 1;
  PoseFitMethod method = PoseFitMethod::kRobust;
  double beta2_rad = 0;
  double beta3_rad = 0;                   // from unit 3
  std::optional<double> beta3_unit2_rad;  // unit 2 sees the same angle as unit 3 (ours)
  size_t samples_used = 0;
  size_t rests = 0;           // robust fit: rests the still samples formed
  double fit_spread_deg = 0;  // robust spread (1.4826 MAD) of the beta2 differences
  // Each unit's gyro against its joints (index = unit, 2..5), when the drive
  // showed them; the pipeline corrects the gyro and takes the joint axis.
  std::array<std::optional<UnitGyroCalibration>, 7> gyro{};
  // False while calib pose runs its second pass (gyros fitted, betas not yet).
  bool angles_fitted = true;
  // Version 3 (issue 22). The joint-angle model with the terms the drive's
  // held-out parts kept (its betas mirror beta2_rad / beta3_rad above); when
  // absent, eqs. 8 and 9 with the betas alone. Its clamp offsets also move
  // where the motion compensation takes each unit to be.
  std::optional<PoseModel> model;
  // Each unit's accelerometer refinement from the drive's rests (index = unit).
  std::array<std::optional<AccelCorrection>, 7> accel{};
  CalibratedEnvelope envelope;
  // What a level's readings held to, so that a later session's readings
  // (`replay --levels`) are taken the same way: from calib pose --levels, or
  // from --can with --levels (the ECU the reference, the readings compared
  // with its estimate at the drive's rests).
  struct LevelReference {
    bool against_gravity = false;  // false: against the crane's column (a level zeroed on it)
    double column_gamma_rad = 0;   // the column's axis as unit 5's gravity angle (the tilt is this - gamma5)
    // Segment 2's and 3's reading less the estimate at the calibration's
    // rests (the boom's bend under the level against the ECU's joint; 0 when
    // the level was the calibration's reference).
    std::array<double, 2> offset_rad{0.0, 0.0};
  };
  std::optional<LevelReference> level;
  // What calib pose measured and decided, one line each (kept in the file
  // for the user; not used to estimate).
  std::vector<std::string> notes;
};

// Design document: plain means over every sample (eqs. 5, 6). Robust (ours):
// over the still samples only, so transients and slews do not bias the
// offsets: the median of each rest's circular median (3 or more rests; else
// of all still samples); unit 2 gets its own beta3. Throws std::runtime_error
// when no sample has units 3, 4 and 5 (or no still sample for kRobust), or
// when the reference never moves (nothing ties gamma to q).
PoseCalibration fit_pose_calibration(const std::vector<PoseSample>& samples, PoseFitMethod method);

struct JointAngles {
  double q2_rad = 0;
  double q3_rad = 0;
};

// Eqs. 8 and 9. gamma indexed by unit; unit 2 is averaged with unit 3 for q3
// when the calibration has it and `gamma2` is given.
JointAngles estimate_joint_angles(const PoseCalibration& cal, double gamma3, double gamma4, double gamma5,
                                  std::optional<double> gamma2 = std::nullopt);

// Joint rates and accelerations of the slew, lift and transfer joints
// (rad/s, rad/s^2), as the units' gyros give them.
struct JointMotion {
  std::array<double, 3> rate_radps{};    // q1, q2, q3
  std::array<double, 3> accel_radps2{};  // their derivatives
};

// Rigid-body acceleration of unit k's mounting point (base frame origin
// fixed) from the joints' motion at joint state q, expressed in the unit's
// frame: what its accelerometer reads on top of gravity. The second
// derivative of the unit's position along q(t) = q + q' t + q'' t^2 / 2 by a
// central difference (step 10 ms, exact for this quadratic path up to the
// chain's own curvature terms, O(h^2)). With only the slew moving this is
// w' x p + w x (w x p) about the slew axis, the centripetal and tangential
// acceleration the design document saw as up to 3 deg of error in slews
// (section 5.1); lift and transfer motions swing units 2-4 by the same law
// about their joints. The extension's own acceleration is not known (no gyro
// sees it) and is left out.
// offset_unit_m: where the unit really sits, in its own frame, relative to
// its chain's frame (calib pose's clamp offsets; zero: Table 2's point).
Eigen::Vector3d rigid_body_acceleration_in_unit(const crane::Kinematics& kinematics, int unit,
                                                const crane::JointState& q, const JointMotion& motion,
                                                const Eigen::Vector3d& offset_unit_m = Eigen::Vector3d::Zero());

// The slew axis in unit 5's frame (constant): unit 5's gyro projected on it
// is the slew rate plus the tractor's own yaw rate.
Eigen::Vector3d slew_axis_in_unit5(const crane::Kinematics& kinematics);

}  // namespace boomsense::pose
