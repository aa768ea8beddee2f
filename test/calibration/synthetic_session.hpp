// Deterministic synthetic still multi-pose temperature-sweep calibration
// sessions with known truth, for tests and bench/calibration. Writes raw
// int16 frames as the 13-column TSV (protocol::format_recording_row).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration/preprocess.hpp"
#include "boomsense/protocol/recording.hpp"

namespace boomsense::calibration::synth {

// Truth of one unit, in the model of imu_calibration.hpp:
//   s = g(T) .* (C^-1 a) + b(T) + noise,  gyro = b_g(T) + noise
// with quadratic b, b_g and linear g around 20 degC.
struct UnitTruth {
  uint32_t serial = 0;
  Vec3 b0{}, b1{}, b2{};          // m/s^2, m/s^2/degC, m/s^2/degC^2
  Vec3 g0{1, 1, 1}, g1{};         // -, 1/degC
  Vec3 cross{};                   // cxy, cxz, cyz
  Vec3 gb0{}, gb1{}, gb2{};       // rad/s, rad/s/degC, rad/s/degC^2
  double temp_offset_degC = 0.0;  // this unit runs a little warmer or cooler

  Vec3 bias_mps2(double t_degC) const;
  Vec3 gain(double t_degC) const;
  Vec3 gyro_bias_radps(double t_degC) const;
};

// Random but plausible truth (fixed seed: same numbers every run).
UnitTruth make_truth(uint32_t serial, uint64_t seed, bool with_cross_axis = true);

struct SessionSpec {
  double rate_hz = 100.0;
  double duration_s = 900.0;
  double start_degC = -10.0;  // the sweep heats from start to end, like a
  double end_degC = 40.0;     // unit taken out of a freezer and then heated
  double accel_noise_mps2 = 0.03;
  double gyro_noise_radps = 0.002;
  double temp_noise_degC = 0.02;
  uint32_t counter_start_us = 4294967295u - 60000000u;  // wraps one minute in
  int64_t epoch_us = 1765000000000000;
  uint64_t seed = 1;
};

// Gravity directions in the calibrated frame: +-x, +-y, +-z, then obliques.
std::vector<Vec3> standard_poses(size_t count);

struct PoseDisturbance {
  double move_at_s = -1.0;  // >= 0: the unit is turned by move_deg about x at this time
  double move_deg = 0.0;
  Vec3 accel_offset_mps2{};  // a bad pose: something pressed on the unit
};

// Rows of one pose for all units, interleaved by sample time.
std::vector<protocol::RecordingRow> generate_pose(const SessionSpec& spec, const std::vector<UnitTruth>& units,
                                                  const Vec3& gravity_dir, size_t pose_index,
                                                  const std::vector<PoseDisturbance>& disturbance = {});

// The largest errors of a fitted calibration against the truth over the
// calibration's temperature range, in 0.25 degC steps, both ends:
// accelerometer bias, relative gain error, gyro bias.
struct CalibrationErrors {
  double bias_mps2 = 0, gain = 0, gyro_radps = 0;
};
CalibrationErrors max_errors(const ImuCalibration& c, const UnitTruth& t);

// Writes rows as a recording with a header comment.
void write_recording(const std::filesystem::path& path, const std::vector<protocol::RecordingRow>& rows);

}  // namespace boomsense::calibration::synth
