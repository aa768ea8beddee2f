// calib pose's held-out fit (issue 22; pose_heldout.cpp), which
// fit_pose_drive() runs for our pipeline.
#pragma once

#include "boomsense/offline/pose_drive.hpp"

namespace boomsense::offline {

PoseDriveReport fit_pose_drive_heldout(const calibration_files::PipelineInputs& in,
                                       const std::filesystem::path& recording,
                                       const crane::JointReferenceSeries& reference, const std::string& reference_name,
                                       const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                                       const std::function<void(const std::string&)>& warn,
                                       const ReplayProgress& progress);

// Pass 1's gyro fits into `cal` (units 2..5). A unit without one is said:
// "unit K: gyro not fitted<against> (why)<instead>".
void take_fitted_gyros(const GyroAxisCollector::Result& gyros, pose::PoseCalibration& cal,
                       const std::function<void(const std::string&)>& warn, const std::string& against,
                       const std::string& instead);

}  // namespace boomsense::offline
