// `boomsense calib pose`: the joint-angle calibration (design document
// section 4.3.2, eqs. 5 and 6; docs/pose.md) from a motion drive and the
// ECU's joint reference.
//
// Two passes over the drive:
//  1. The gyros against the ECU (pose::GyroAxisFit): each of units 2-5 has
//     its gyro integrated over 0.25 s windows and regressed on how far the
//     ECU says its joints turned meanwhile; the ECU's latency is whichever of
//     a few candidates fits best. This gives each unit's gyro correction and
//     the joint's axis in its frame. A unit the drive did not turn enough,
//     or whose fit is implausible, keeps its gyro as calibrated and Table 2's
//     axis, with a warning naming why.
//  2. The drive again with those corrections, without offsets yet: the
//     pipeline gives the units' gammas on its output grid while the
//     reference pose drives the motion compensation. Each grid point the
//     reference covers becomes a pose::PoseSample; it is "still" when the
//     ECU says no joint moved (less than still_travel_deg, 5 mm for the
//     extension) over the settle_s before it and the 0.5 s after it. The
//     IMUs' own rest test is not asked: a real crane's ringing and its
//     tool's sway keep it from ever passing (on crane-dev it found 0 still
//     samples in a drive with seven rests).
// Then the offsets (robust: per-rest medians, docs/pose.md), and unit 2
// joins unit 3 for q3 only where it makes the drive's q3 better by 5 % or
// more (it rides the telescope, whose acceleration nothing compensates).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/offline/csv_files.hpp"
#include "boomsense/offline/drive_parts.hpp"
#include "boomsense/offline/replay.hpp"
#include "boomsense/pose/accel_refinement.hpp"
#include "boomsense/pose/gyro_axes.hpp"
#include "boomsense/pose/gyro_refinement.hpp"
#include "boomsense/pose/joint_angles.hpp"
#include "boomsense/pose/pose_model.hpp"
#include "boomsense/timing/error_stats.hpp"

namespace boomsense::offline {

struct PoseDriveParams {
  pose::PoseFitMethod method = pose::PoseFitMethod::kRobust;
  double still_travel_deg = 0.1;  // a joint moving less than this over the still window is still [deg]
  double settle_s = 1.5;          // ... still this long before the sample [s]
  double still_after_s = 0.5;     // ... and this long after [s]
  // The robust fit needs this much rest; fewer still samples fall back to
  // the design document's means over all samples (with a warning). 0.5 s at
  // the 100 Hz output grid. [samples]
  size_t min_still_samples = 50;
  bool fit_gyros = true;                                        // pass 1 (false: the design document's pipeline)
  double gyro_window_s = 0.25;                                  // pass 1's integration windows [s]
  // How much later the ECU stamps a joint state than it happened (its
  // processing and its filter; the IMU samples' own DLPF delay taken off):
  // its reading stamped t + L describes time t. Candidates [s].
  std::vector<double> ecu_latencies_s{0.0, 0.005, 0.01, 0.02, 0.03, 0.04, 0.06};
  pose::GyroAxisFit::Params gyro_fit;
  double unit2_gain = 0.95;  // unit 2 joins q3 if the drive's q3 RMSE falls below this share
  // A fit whose own drive it misses by more than this (q2 or q3 RMSE) is
  // refused: the reference and the recording disagree (another drive, a
  // clock offset, a joint's sign), and no calibration can fix that. Real
  // cranes land at 0.1-0.6 deg; 2 deg leaves room for a poor mounting. [deg]
  double max_in_sample_rmse_deg = 2.0;
  // The reference is tried shifted by up to this much against the recording;
  // a shift that explains the drive far better is reported. [s]
  double max_reference_shift_s = 2.0;
  double reference_shift_step_s = 0.02;  // [s]
  // Issue 22: the accelerometer refined from the rests, the model's terms
  // and the gyros' correction each kept only where the drive's held-out
  // parts say they predict better (false: the fit of issue 12, every term).
  bool heldout = true;
  pose::AccelRefinementParams accel;
  pose::GyroRefinementParams gyro_refinement;
  bool gyro_by_gravity = true;  // refine the gyros' axes by gravity between rests
  // Without an ECU: a rest is where every angle unit turns slower than this
  // (0.1 s means) over the settle window [deg/s]; a level reading farther
  // than this (and 4 spreads) from the others is dropped [deg].
  double level_rest_rate_dps = 0.25;
  double level_outlier_deg = 0.3;
  pose::PoseModelParams model;
  // The model's terms given (calib pose --terms) instead of chosen held out.
  std::optional<pose::PoseModelTerms> forced_terms;
  double lever_probe_m = 0.1;  // the clamp offset the lever-arm replays shift the units by [m]
  double gyro_min_gain = 0.02;  // the share by which the gyros' correction must lower the held-out score (with the
                                // ECU), or may raise it (without; pose::GyroDecision)
};

// Turns the pipeline's angle outputs into pose samples (attach before the run).
class PoseSampleCollector {
 public:
  PoseSampleCollector(pipeline::Pipeline& pipeline, const crane::JointReferenceSeries& reference,
                      PoseDriveParams params);
  const std::vector<pose::PoseSample>& samples() const { return samples_; }
  uint64_t outside_reference() const { return outside_reference_; }

 private:
  void on_angles(const pipeline::AngleOutput& o);

  const pipeline::Pipeline& pipeline_;
  const crane::JointReferenceSeries& reference_;
  PoseDriveParams params_;
  std::vector<pose::PoseSample> samples_;
  uint64_t outside_reference_ = 0;
};

// Pass 1's accumulation (attach before the run): the units' gyros over
// windows against the reference's turns, for each latency candidate.
class GyroAxisCollector {
 public:
  GyroAxisCollector(pipeline::Pipeline& pipeline, const crane::JointReferenceSeries& reference, PoseDriveParams params);

  struct UnitResult {
    std::optional<pose::UnitGyroCalibration> fit;
    std::string why_not;  // when not fitted
  };
  struct Result {
    double latency_s = 0;
    std::array<UnitResult, 7> units{};  // by unit number, 2..5
  };
  // The latency that fits the gyros best, and each unit's fit at it.
  Result result() const;

 private:
  struct Window {
    bool open = false;
    double start_s = 0, last_s = 0;
    Eigen::Vector3d integral = Eigen::Vector3d::Zero();
  };
  void on_sample(int unit, double t_s, const Eigen::Vector3d& gyro);
  void close(int unit, const Window& w);

  const crane::JointReferenceSeries& reference_;
  PoseDriveParams params_;
  std::array<Window, 7> windows_{};
  std::vector<std::array<std::optional<pose::GyroAxisFit>, 7>> fits_;  // [latency][unit]
};

struct PoseFitReport {
  pose::PoseCalibration calibration;
  pose::PoseFitMethod used = pose::PoseFitMethod::kRobust;
  size_t samples = 0;
  size_t still_samples = 0;
  bool fell_back = false;  // too few still samples: design-document means used instead
  // Unit 2's part in q3: the drive's q3 RMSE with and without it (deg); NaN when it has no beta3.
  double q3_rmse_with_unit2_deg = 0, q3_rmse_without_unit2_deg = 0;
  bool unit2_used = false;
  // The fitted calibration applied to the same samples (in-sample check), deg.
  timing::ErrorStats q2_error_deg, q3_error_deg;
  // The shift of the reference's time that fits the drive best (positive:
  // the reference runs late), and the q2 RMSE there [s, deg]; set when that
  // shift is at least 0.1 s and halves the RMSE, i.e. the clocks disagree.
  std::optional<double> reference_shift_s;
  double q2_rmse_at_shift_deg = 0;
};

// Fits the samples (pose::fit_pose_calibration), decides unit 2's part, and
// scores it in sample. Throws std::runtime_error (from the fit) when the
// samples cannot give a calibration.
// Throws std::runtime_error when the fit misses its own drive by more than
// params.max_in_sample_rmse_deg (the message names a clock shift if one
// explains the drive).
PoseFitReport fit_pose_samples(const std::vector<pose::PoseSample>& samples, const PoseDriveParams& params);

// What the held-out choice of issue 22 measured and decided.
struct HeldOutReport {
  bool ran = false;
  size_t rests = 0, slew_phases = 0, parts = 0;
  struct Unit {
    int unit = 0;
    size_t poses = 0, rests = 0;
    pose::AccelRefinement accel;
  };
  std::vector<Unit> accel;
  pose::ModelSelection with_gyros, without_gyros;
  bool gyros_used = false;
  std::string gyro_decision;        // one line
  std::vector<std::string> gyro_refinement;  // per unit, one line each
  std::vector<std::string> lacks;   // what the drive does not show (calib pose warns each)
  // Without an ECU (calib pose --levels):
  bool levels = false;
  size_t level_readings = 0;                // used
  std::vector<std::string> level_dropped;   // one line each: which reading and why
  std::string column;                       // how the column's axis was found
  std::string level_reference;              // which horizontal the readings hold to, and why
};

struct PoseDriveReport {
  PoseFitReport fit;
  GyroAxisCollector::Result gyros;  // pass 1 (empty when not run)
  bool gyros_fitted = false;
  HeldOutReport heldout;
  uint64_t outside_reference = 0;  // grid points the reference did not cover (not used)
  pipeline::PipelineStats stats;   // of pass 2's replay (frames the pipeline did not use)
};

// The whole of `calib pose` but writing: both passes, collects, fits.
// Errors name the recording and the reference (`reference_name`). Units whose
// gyro could not be fitted and a fall-back to the design document's means are
// warned about.
PoseDriveReport fit_pose_drive(const calibration_files::PipelineInputs& inputs, const std::filesystem::path& recording,
                               const crane::JointReferenceSeries& reference, const std::string& reference_name,
                               const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                               const std::function<void(const std::string&)>& warn = {},
                               const ReplayProgress& progress = {});

// `calib pose --levels`: the same calibration with no ECU, from a digital
// level's readings at the drive's rests (INTERFACES section 5; issue 23;
// pose_levels.cpp). Throws std::runtime_error with the reason when the
// readings are too thin (one rest, one segment, readings at moving times).
PoseDriveReport fit_pose_levels(const calibration_files::PipelineInputs& inputs, const std::filesystem::path& recording,
                                const std::vector<LevelReading>& readings, const std::string& levels_name,
                                const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                                const std::function<void(const std::string&)>& warn = {},
                                const ReplayProgress& progress = {});

// `calib pose --can --levels`: after the ECU's fit, the level's readings of
// the same drive against the calibration's estimate (one more pass, without
// the ECU's extension, as later sessions replay), kept in `cal.level` for
// `replay --levels` (session_rezero.hpp). Readings not used are warned
// about; returns the line it adds to the calibration's notes. Throws as
// rezero_from_levels does.
std::string keep_level_reference(pose::PoseCalibration& cal, const calibration_files::PipelineInputs& inputs,
                                 const std::filesystem::path& recording, const std::vector<LevelReading>& readings,
                                 const std::string& levels_name, const pipeline::PipelineParams& pipeline_params,
                                 const std::function<void(const std::string&)>& warn = {});

}  // namespace boomsense::offline
