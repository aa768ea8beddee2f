// `boomsense calib pose`: the joint-angle calibration (design document
// section 4.3.2, eqs. 5 and 6; docs/pose.md) from a motion drive and the
// ECU's joint reference.
//
// The drive runs through the pipeline without a pose calibration: it gives
// the units' gammas on its output grid while the reference pose drives the
// slew compensation. Each grid point the reference covers becomes a
// pose::PoseSample; it is "still" when units 3-5 are at rest by the
// pipeline's test and the reference joints q1..q3 moved less than
// still_rate over the still_span around it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/offline/replay.hpp"
#include "boomsense/pose/joint_angles.hpp"
#include "boomsense/timing/error_stats.hpp"

namespace boomsense::offline {

struct PoseDriveParams {
  pose::PoseFitMethod method = pose::PoseFitMethod::kRobust;
  double still_rate_degps = 0.2;  // reference joints moving slower than this are still [deg/s]
  double still_span_s = 0.5;      // ... compared this far before and after the sample [s]
  // The robust fit needs this much rest; fewer still samples fall back to
  // the design document's means over all samples (with a warning). 0.5 s at
  // the 100 Hz output grid. [samples]
  size_t min_still_samples = 50;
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

struct PoseFitReport {
  pose::PoseCalibration calibration;
  pose::PoseFitMethod used = pose::PoseFitMethod::kRobust;
  size_t samples = 0;
  size_t still_samples = 0;
  bool fell_back = false;  // too few still samples: design-document means used instead
  // The fitted calibration applied to the same samples (in-sample check), deg.
  timing::ErrorStats q2_error_deg, q3_error_deg;
};

// Fits the samples (pose::fit_pose_calibration) and scores it in sample.
// Throws std::runtime_error (from the fit) when the samples cannot give a
// calibration.
PoseFitReport fit_pose_samples(const std::vector<pose::PoseSample>& samples, const PoseDriveParams& params);

struct PoseDriveReport {
  PoseFitReport fit;
  uint64_t outside_reference = 0;  // grid points the reference did not cover (not used)
};

// The whole of `calib pose` but writing: replays the drive, collects, fits.
// Errors name the recording and the reference (`reference_name`).
// A fall-back to the design document's means is warned about before the fit.
PoseDriveReport fit_pose_drive(const pipeline::PipelineInputs& inputs, const std::filesystem::path& recording,
                               const crane::JointReferenceSeries& reference, const std::string& reference_name,
                               const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                               const std::function<void(const std::string&)>& warn = {},
                               const ReplayProgress& progress = {});

}  // namespace boomsense::offline
