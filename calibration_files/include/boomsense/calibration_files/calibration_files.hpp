// The joint-angle and impact calibrations in the calibration directory, next
// to the per-serial IMU calibrations (imu_calibration_file.hpp):
// DIR/pose.json and DIR/impacts.json, and everything a Pipeline is built from.
// JSON, human-readable, with a "version" (readers refuse a newer one).
#pragma once

#include <filesystem>
#include <optional>

#include "boomsense/pipeline/pipeline.hpp"

namespace boomsense::calibration_files {

std::filesystem::path pose_calibration_path(const std::filesystem::path& dir);
std::filesystem::path impact_calibration_path(const std::filesystem::path& dir);

// Writes via a temporary file and rename, so a crash never leaves half a file.
// Both refuse a `path` that is one of `inputs` (protocol::OutputFile).
void write_pose_calibration(const pose::PoseCalibration& cal, const std::filesystem::path& path,
                            const std::vector<std::filesystem::path>& inputs = {});
void write_impact_calibration(const pipeline::ImpactCalibration& cal, const std::filesystem::path& path,
                              const std::vector<std::filesystem::path>& inputs = {});

// Throw protocol::ParseError "PATH: what" on unreadable or malformed files
// ("PATH:LINE: not valid JSON: ..." for a syntax error).
pose::PoseCalibration read_pose_calibration(const std::filesystem::path& path);
pipeline::ImpactCalibration read_impact_calibration(const std::filesystem::path& path);

// nullopt when the file does not exist.
std::optional<pose::PoseCalibration> load_pose_calibration(const std::filesystem::path& dir);
std::optional<pipeline::ImpactCalibration> load_impact_calibration(const std::filesystem::path& dir);

// Everything a Pipeline is built from: the crane TOML and the calibration
// directory (imu-<serial>.json, pose.json, impacts.json). Shared by the
// offline tool and the live client.
struct PipelineInputs {
  crane::CraneConfig crane;
  calibration::CalibrationSet imu;
  std::optional<pose::PoseCalibration> pose;
  std::optional<pipeline::ImpactCalibration> impacts;
  // Every file read: the crane TOML and each calibration file loaded. A
  // command adds its own inputs and never writes over any of them.
  std::vector<std::filesystem::path> files;
};

// Throws std::runtime_error naming the file on any problem. A calibration
// directory that does not exist is an error; missing IMU calibrations are a
// warning (SI scaling only).
// `calib pose` and `calib impacts` pass false for the calibration they are
// about to replace, so an outdated or broken one never blocks a new fit.
struct LoadCalibrations {
  bool pose = true;
  bool impacts = true;
};
PipelineInputs load_pipeline_inputs(const std::filesystem::path& crane_toml, const std::filesystem::path& calib_dir,
                                    LoadCalibrations which = {});

}  // namespace boomsense::calibration_files
