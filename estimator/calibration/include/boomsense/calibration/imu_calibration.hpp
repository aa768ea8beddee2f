// A unit's temperature-dependent IMU calibration, its file, and applying it.
//
// Model (design document eq 2, extended by cross-axis terms):
//   u_i = (s_i - b_i(T)) / g_i(T)            per axis, s scaled to SI
//   a   = C u,  C = [1 cxy cxz; 0 1 cyz; 0 0 1]   (C = I: eq 2 exactly)
// b(T), g(T) are tables over temperature knots, interpolated linearly and held
// constant outside [min_degC, max_degC] (the range the data covered), where
// the applier warns once per unit. Gyro: a = s - b_g(T) (unity gain, 4.1).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "boomsense/calibration/preprocess.hpp"
#include "boomsense/protocol/recording.hpp"

namespace boomsense::calibration {

inline constexpr int kCalibrationFileVersion = 1;

struct CalibrationKnot {
  double temp_degC = 0.0;
  Vec3 accel_bias_mps2{};
  Vec3 accel_gain{1.0, 1.0, 1.0};
  Vec3 gyro_bias_radps{};
};

// Held-out score of one fitting method (leave one pose out).
struct MethodScore {
  std::string method;
  double heldout_rms_mps2 = 0.0;  // RMS of |a| - g over every held-out pose's points
  double heldout_gyro_rms_radps = 0.0;
  size_t folds = 0;
  // The cross-axis terms' jackknife standard deviation over the folds
  // (sqrt((n-1)/n sum (c_i - mean)^2)); 0 for methods without them.
  Vec3 cross_sigma{};
};

// One regression point of a still pose as calib imu fitted it: the smoothed
// temperature and the accelerometer scaled to SI, uncalibrated. calib pose
// refits the accelerometer with these and the drive's rests (issue 22).
struct PoseEvidencePoint {
  double temp_degC = 0.0;
  Vec3 accel_mps2{};
};

struct ImuCalibration {
  int version = kCalibrationFileVersion;
  uint32_t serial = 0;
  std::string method;     // "design-document", "per-temperature-robust", "joint", "joint-cross-axis"
  double min_degC = 0.0;  // temperature range covered by the data
  double max_degC = 0.0;
  std::vector<CalibrationKnot> knots;  // ascending temperature
  Vec3 accel_cross{};                  // cxy, cxz, cyz of C (0 when not fitted)
  // Their uncertainty (jackknife over the leave-one-pose-out folds); all
  // negative when the method does not fit them or no fold could run.
  Vec3 accel_cross_sigma{-1.0, -1.0, -1.0};
  // Diagnostics written to the file (not used when applying).
  std::vector<std::string> pose_files;
  std::vector<double> pose_rms_mps2;  // per pose, RMS of |a| - g over its points, after the fit
  std::vector<std::vector<PoseEvidencePoint>> pose_points;  // per pose (may be empty: older files)
  std::vector<MethodScore> scores;
  double gravity_mps2 = protocol::kGravity_mps2;

  // Interpolated knot at T (clamped to [min_degC, max_degC]).
  CalibrationKnot at(double temp_degC) const;
  // eq 2 plus cross-axis; NaN temperature gives NaN.
  Vec3 accel_mps2(const Vec3& scaled_mps2, double temp_degC) const;
  Vec3 gyro_radps(const Vec3& scaled_radps, double temp_degC) const;
};

// What the replay / live pipeline gets for one sample.
struct CalibratedSample {
  Vec3 accel_mps2{};
  Vec3 gyro_radps{};
  bool calibrated = false;  // false: no calibration for this serial, SI scaling only
};

// Where the calibration set's warnings go (the tools and the client print
// them: calibration_files::warn_to_stderr); none by default.
using WarningSink = std::function<void(const std::string&)>;

// All IMU calibrations of a directory, by serial. The replay and live client
// call apply() per row with the unit's smoothed temperature (offline:
// gaussian_smooth_zero_delay with hold_edges; live: CausalTemperatureSmoother).
class CalibrationSet {
 public:
  CalibrationSet() = default;

  void add(ImuCalibration cal);
  const ImuCalibration* find(uint32_t serial) const;
  size_t size() const { return units_.size(); }
  void set_warning_sink(WarningSink warn) { warn_ = std::move(warn); }

  // SI scaling + calibration at temp_degC. Warns once per serial when the
  // temperature is outside the calibrated range, and once when a serial has
  // no calibration (then scaled values are returned, calibrated = false).
  CalibratedSample apply(const protocol::RecordingRow& row, double temp_degC);

 private:
  struct Unit {
    ImuCalibration cal;
    bool warned_range = false;
  };
  std::map<uint32_t, Unit> units_;
  std::map<uint32_t, bool> warned_missing_;
  WarningSink warn_;
};

}  // namespace boomsense::calibration
