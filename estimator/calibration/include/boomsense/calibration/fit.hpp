// Temperature calibration of one unit from still poses (design document 4.1).
//
// 1. Each pose's series is reduced to regression points: at a temperature T,
//    a regression line per axis over the samples within a one-degree window
//    centred on T, evaluated at T (the "temperature bias script").
// 2. Fits, all with Ceres:
//    - design-document: per even degree, gain and bias per axis from the
//      poses (Won and Golnaraghi, eq 3: s = a g + b, |a| = g_earth), plain
//      least squares; gyro bias by the trimmed mean of eq 4; unity gyro gain.
//    - per-temperature-robust: the same with a Cauchy loss on each pose.
//    - joint: b(T), g(T), b_gyro(T) piecewise linear over 2-degree knots,
//      with a second-difference smoothness prior, all temperatures and poses
//      in one problem, Cauchy loss on each point.
//    - joint-cross-axis: the same plus the three cross-axis terms of C.
// 3. Leave-one-pose-out: each method refitted without one pose and scored on
//    it (RMS of |a| - g_earth and of |gyro|).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration/preprocess.hpp"

namespace boomsense::calibration {

// Regression value of one pose at one temperature.
struct PosePoint {
  double temp_degC = 0.0;
  Vec3 accel_mps2{};
  Vec3 gyro_radps{};
  size_t samples = 0;
};

// One unit's still pose, reduced (the series itself is not kept).
struct PoseData {
  std::string file;
  uint32_t serial = 0;
  double min_degC = 0.0;  // smoothed temperature range of the pose
  double max_degC = 0.0;
  Vec3 gravity_dir{};         // mean accelerometer direction (unit vector)
  double max_move_deg = 0.0;  // largest direction change between 1 s means 2 s apart
  double move_t_s = 0.0;      // where it happened
  size_t samples = 0;
  std::vector<PosePoint> points;  // every `step` degrees (0.5 by default)
};

struct ReduceParams {
  double step_degC = 1.0;    // a point every degree: windows just touch, points independent; even degrees on the grid
  double window_degC = 1.0;  // design document: one-degree window centred on the point
  double margin_degC = 0.5;  // design document: half-degree margin at both ends
  size_t min_samples = 20;   // a point needs this many samples in its window
  double chunk_s = 1.0;      // movement check: 1 s means compared 2 s apart
};

// Regression points of a series at T = k * step within [min + margin, max - margin].
std::vector<PosePoint> regression_points(const UnitSeries& series, const ReduceParams& params = {});
PoseData reduce_pose(const UnitSeries& series, const std::string& file, const ReduceParams& params = {});

enum class FitMethod { kDesignDocument, kPerTemperatureRobust, kJoint, kJointCrossAxis };
const char* to_string(FitMethod method);

struct FitParams {
  double gravity_mps2 = protocol::kGravity_mps2;
  double robust_scale_mps2 = 0.05;    // Cauchy scale on |a| - g (robust methods)
  double knot_step_degC = 2.0;        // joint model knots (even degrees)
  double point_sigma_mps2 = 0.005;    // expected noise of a regression point
  double bias_curvature_mps2 = 0.02;  // prior std of the second difference per knot
  double gain_curvature = 2e-4;
  double gyro_point_sigma_radps = 5e-4;
  double gyro_curvature_radps = 2e-3;
  double gyro_robust_scale_radps = 5e-3;
  double cross_prior = 0.01;  // prior std of each cross-axis term: MPU-6050 cross-axis sensitivity +-2 %; holds a term
                              // the poses cannot see near 0
  size_t min_poses = 6;
};

// Fits one method on `poses` within [min_degC, max_degC]. Throws
// std::runtime_error if no temperature has at least min_poses poses.
// `start` (optional) is the initial guess of the joint methods, e.g. the fit
// on all poses when refitting without one.
ImuCalibration fit_calibration(uint32_t serial, std::span<const PoseData> poses, FitMethod method, double min_degC,
                               double max_degC, const FitParams& params = {}, const ImuCalibration* start = nullptr);

// RMS over a pose's points (within the calibration's range) of |a| - g and |gyro|.
struct PoseResidual {
  double accel_rms_mps2 = 0.0;
  double gyro_rms_radps = 0.0;
  size_t points = 0;
};
PoseResidual pose_residual(const ImuCalibration& cal, const PoseData& pose, double gravity_mps2);

// Leave-one-pose-out score of a method (needs min_poses + 1 poses).
MethodScore heldout_score(uint32_t serial, std::span<const PoseData> poses, FitMethod method, double min_degC,
                          double max_degC, const FitParams& params = {}, const ImuCalibration* start = nullptr);

}  // namespace boomsense::calibration

namespace boomsense::calibration {

// Checks and fit of one unit over all its poses: the `calib imu` core.
struct SessionOptions {
  FitParams fit{};
  bool auto_method = true;               // joint or joint-cross-axis, whichever scores better held out
  FitMethod method = FitMethod::kJoint;  // used when auto_method is false
  bool heldout = true;                   // score every method leave-one-pose-out
  double move_threshold_deg = 3.0;       // a pose whose direction turns more is dropped
  double distinct_pose_deg = 10.0;       // poses closer than this count as one
  double min_range_degC = 4.0;           // covered by min_poses poses, or an error
};

// Throws std::runtime_error (one line, naming the serial and the files) for:
// fewer than min_poses distinct poses, or a too narrow temperature range.
// Warns (naming serial and file) about a unit missing from some recordings,
// a pose that moved (dropped), a pose without usable temperature range
// (dropped), and a pose that fits much worse than the others.
ImuCalibration calibrate_unit(uint32_t serial, std::vector<PoseData> poses, std::span<const std::string> all_files,
                              const SessionOptions& options, const WarningSink& warn);

}  // namespace boomsense::calibration
