// The joint-angle model calib pose fits, and the held-out choice of its
// terms (issue 22).
//
// The design document's eqs. 8 and 9 with what a real crane adds, each a
// handful of parameters from physics, each kept only where the drive's
// held-out parts say it predicts better:
//
//   q2      = beta2 - gamma4' + gamma5' + b2 . f(q)
//   q2 + q3 = beta3 - gamma3' + gamma5' + b3 . f(q)     (unit 2 may join unit 3)
//
// - gamma_k' = gamma_k + G_k p_k: unit k's in-plane angle with its clamp's
//   position offset p_k from Table 2's (metres: 2 components in its joint
//   plane, e1 and e2, and one along the joint's axis, across the boom). The
//   slew's centripetal and tangential acceleration at the unit goes with
//   where the unit really is; a decimetre at 30 deg/s is 0.03 m/s^2, 0.16
//   deg of false tilt. Across the boom it is a sideways acceleration, which
//   the accelerometer's low-pass (in a frame that follows the gyro) turns
//   into the boom's plane as the boom slews: an error of one sign per slew
//   direction, and an overshoot when the slew stops (docs/pose.md). G_k
//   (rad/m) is measured: the same drive replayed with the compensation at a
//   shifted position, so the attitude filter's own response is in it
//   (offline/pose_flow.cpp, run_passes).
// - f(q) = (cos iota_inner, cos iota_outer): the cosines of the inner and
//   outer booms' inclinations (q2, and q2 + q3 + 90 deg). A cantilever's
//   slope under its own weight and a tip load is proportional to the load
//   across it, g cos(iota) (Gere and Timoshenko, beam-deflection tables);
//   the inner boom's tip turns with the outer boom's moment about the elbow
//   (cos iota_outer), and the column leans under the boom's moment about
//   its foot (both). Linear in the unknown masses and stiffnesses, so b2,
//   b3 are two coefficients each; they extrapolate as the cosines do.
//
// Held out: the drive is split into parts (a rest and the motion that
// follows it); each candidate is fitted on all parts but one (on their rests
// and steady slews) and scores the one left out (every sample of it, moving
// too) against the reference. Terms are added one at a time, the best of
// those that improve the held-out lift + transfer RMSE by at least
// min_gain and by more than the standard error of its per-part gains (the
// one-standard-error rule of cross-validation, Breiman et al. 1984; Hastie,
// Tibshirani and Friedman, 7.10): with a dozen parts, a term that wins on
// average by luck of a few parts would be kept otherwise, and a bending term
// fitted over a narrow range of poses then extrapolates its noise.
#pragma once

#include <array>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace boomsense::pose {

inline constexpr int kModelUnits = 7;  // indexed by unit number, 2..5 used

// One output-grid point of the calibration drive.
struct ModelSample {
  double t_s = 0;
  std::array<double, kModelUnits> gamma_rad{};
  std::array<bool, kModelUnits> valid{};
  // d gamma_k / d p_k along the unit's in-plane axes e1, e2 and its joint's
  // axis [rad/m].
  std::array<std::array<double, 3>, kModelUnits> lever_rad_per_m{};
  double q2_ref_rad = 0, q3_ref_rad = 0;  // the reference (latency-corrected)
  std::array<double, 2> bend{};           // f(q_ref)
  int part = -1;                          // held-out part (-1: in none)
  // What the fit uses: rests, and slews with the boom otherwise still (the
  // lever arms show only there); not other motion (the reference's lag, the
  // booms' ringing).
  enum class Kind { kMoving, kRest, kSlew } kind = Kind::kMoving;
  int group = -1;          // the rest's or the slew's number (each one vote in the fit)
  bool in_slew = false;    // inside a constant-rate slew phase (the "max in slews" figure)
};

struct PoseModelTerms {
  bool lever_arms = false;  // p_3, p_4, p_5 (and p_2 with unit 2)
  bool bend_inner = false;  // cos(iota_inner) in both equations
  bool bend_outer = false;  // cos(iota_outer) in both equations
  bool unit2 = false;       // unit 2 joins unit 3 for q2 + q3
  std::string describe() const;
};

// Per-unit 3-vectors, all zero (Eigen's own default leaves them unset).
inline std::array<Eigen::Vector3d, kModelUnits> zero_offsets() {
  std::array<Eigen::Vector3d, kModelUnits> a;
  for (auto& v : a) v.setZero();
  return a;
}

struct PoseModel {
  PoseModelTerms terms;
  double beta2_rad = 0, beta3_rad = 0, beta3_unit2_rad = 0;
  std::array<Eigen::Vector3d, kModelUnits> offset_m = zero_offsets();  // p_k in unit k's (e1, e2, axis) [m]
  Eigen::Vector2d bend_q2_rad = Eigen::Vector2d::Zero(), bend_q3_rad = Eigen::Vector2d::Zero();
  Eigen::Vector2d bend_q3_unit2_rad = Eigen::Vector2d::Zero();
  // Each regressor f_j's range over the votes the fit had (rests and slews).
  // Outside it the bending terms hold their value at the nearer end instead
  // of extrapolating the line (issue 22): a drive whose outer boom stayed
  // within 32 deg of level fits the outer term on f 0.85..1.0, and on one
  // held-out crane that term carried to a session at f 0.3..0.77 gave 0.4 to
  // 0.5 deg of bias where the offsets alone gave 0.1. Held at the end, a real
  // cos-law bending is still corrected up to the end, and a term that partly
  // fitted something else (an accelerometer's attitude-dependent error) adds
  // no more than it did on the drive. Unbounded: the line everywhere (a
  // pose.json without "bend_f_range").
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  std::array<double, 2> bend_f_min{-kInf, -kInf}, bend_f_max{kInf, kInf};
};

// f(q): the bend regressors at joint angles q2, q3 [rad].
std::array<double, 2> bend_regressors(double q2_rad, double q3_rad);

struct ModelAngles {
  double q2_rad = 0, q3_rad = 0;
};
// The model at a sample (its gammas and lever gradients; f from `q_for_bend`,
// the reference when fitting, the previous estimate at run time).
ModelAngles evaluate(const PoseModel& m, const ModelSample& s, const std::array<double, 2>& bend);

struct PoseModelParams {
  double prior_offset_m = 0.08;  // a clamp sits within a decimetre of the drawing: the profile and its brackets leave little choice
  double prior_bend_deg = 0.5;   // the booms' and the column's bending at 1 g across them
  double huber_deg = 0.01;       // robust loss scale of the fit: below the rests' scatter, so the fit is a median of the votes (a rest disturbed by a swinging tool is one vote, not a pull)
  int irls_iterations = 30;
  double min_gain = 0.02;  // a term stays only if it lowers the held-out score by 2 %
  bool one_standard_error = true;  // ... and by more than the standard error of its per-part gains
};

// Weighted least squares over the samples with `kind != kMoving` and
// `part != skip` (each rest and each slew phase one vote). Throws
// std::runtime_error when no rest remains.
PoseModel fit_pose_model(const std::vector<ModelSample>& samples, const PoseModelTerms& terms,
                         const PoseModelParams& params, int skip_part = -1);

struct HeldOutScore {
  PoseModelTerms terms;
  double lift_rmse_deg = 0, transfer_rmse_deg = 0, slew_max_deg = 0;
  double extrapolation_rmse_deg = 0;  // lift + transfer RMSE on the parts outside the others' rest poses
  size_t parts = 0, samples = 0, extrapolation_parts = 0;
  std::map<int, double> part_ms_deg2;  // per held-out part: mean of e2^2 + e3^2 over its samples
  double score() const { return lift_rmse_deg + transfer_rmse_deg; }
};

// Leave one part out over every part that has samples.
HeldOutScore heldout_score(const std::vector<ModelSample>& samples, const PoseModelTerms& terms,
                           const PoseModelParams& params);

// The paired per-part gain of `after` over `before` (mean squared error of
// lift + transfer, deg^2), over the parts both scored: its mean and standard
// error (infinite below two parts).
struct PartGain {
  double mean_deg2 = 0, standard_error_deg2 = 0;
  size_t parts = 0;
  // Positive by more than one standard error: not the luck of a few parts.
  bool beyond_chance() const { return mean_deg2 > standard_error_deg2; }
};
PartGain paired_part_gain(const HeldOutScore& before, const HeldOutScore& after);

// One round of the forward selection. Of the candidates (each one more
// term than `current`), the one to keep: the best-scoring that lowers the
// held-out score by min_gain and (one_standard_error) by more than the
// standard error of its per-part gains; nullopt when none does. A better
// one whose gain is within chance does not end the round, the next is tried
// (on crane-dev's levels drive the outer boom's bending, 0.175 -> 0.149 deg
// but within one standard error over 4 parts, had kept unit 2, 0.175 ->
// 0.154 and beyond it, from being tried at all). One line per candidate
// looked at goes to `steps`.
struct TermCandidate {
  HeldOutScore score;
  std::string name;
};
std::optional<size_t> choose_next_term(const HeldOutScore& current, const std::vector<TermCandidate>& round,
                                       const PoseModelParams& params, std::vector<std::string>& steps);

// How the model's held-out parts judge the gyros' correction, each unit's
// having passed its own held-out test before (the ECU's rates, or gravity
// between rests). kMustHelp: kept when it lowers the best score by
// min_gain; the ECU's parts hold every moving sample against the
// reference, so they see what the gyros do. kVetoOnly: kept unless it
// raises the score by min_gain and beyond chance (the standard error of
// its per-part losses); without an ECU the parts have a reference at the
// rests and in a few slews only, where a correction that matters most in
// slews scores as a tie.
enum class GyroDecision { kMustHelp, kVetoOnly };
bool keep_gyro_correction(const HeldOutScore& with, const HeldOutScore& without, GyroDecision rule, double min_gain);

struct ModelSelection {
  PoseModelTerms chosen;
  std::vector<HeldOutScore> tried;  // in the order tried; tried[0] is the offsets alone
  std::vector<std::string> steps;   // what was added and why (one line each)
};
// Greedy forward selection from the offsets alone. `allowed` says which
// terms may be tried (a drive without slews cannot have lever arms).
ModelSelection select_pose_model(const std::vector<ModelSample>& samples, const PoseModelTerms& allowed,
                                 const PoseModelParams& params);

}  // namespace boomsense::pose
