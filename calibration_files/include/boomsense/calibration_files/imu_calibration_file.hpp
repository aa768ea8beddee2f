// A unit's IMU calibration as a file: DIR/imu-<serial>.json, human-readable
// JSON with a version (docs/calibration.md), and the directory of them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "boomsense/calibration/imu_calibration.hpp"

namespace boomsense::calibration_files {

std::filesystem::path calibration_file_name(const std::filesystem::path& dir, uint32_t serial);
// Refuses a `path` that is one of `inputs` (protocol::OutputFile).
void write_calibration(const calibration::ImuCalibration& cal, const std::filesystem::path& path,
                       const std::vector<std::filesystem::path>& inputs = {});
// Throws std::runtime_error "PATH: reason" for a bad or unsupported file.
calibration::ImuCalibration read_calibration(const std::filesystem::path& path);

// Writes "boomsense: warning: ..." to stderr.
void warn_to_stderr(const std::string& message);

// Every imu-*.json in dir, with `warn` as the set's warning sink; the files
// read are appended to `files_read` (inputs a command must never
// overwrite). Throws std::runtime_error naming a bad file, a second file of
// one serial, or a missing directory.
calibration::CalibrationSet load_calibration_directory(const std::filesystem::path& dir,
                                                       std::vector<std::filesystem::path>* files_read = nullptr,
                                                       calibration::WarningSink warn = warn_to_stderr);

}  // namespace boomsense::calibration_files
