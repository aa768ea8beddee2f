#include "boomsense/calibration/imu_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace boomsense::calibration {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

CalibrationKnot ImuCalibration::at(double temp_degC) const {
  if (knots.empty()) return {};
  const double t = std::clamp(temp_degC, min_degC, max_degC);
  if (t <= knots.front().temp_degC) return knots.front();
  if (t >= knots.back().temp_degC) return knots.back();
  const auto hi = std::upper_bound(knots.begin(), knots.end(), t,
                                   [](double v, const CalibrationKnot& k) { return v < k.temp_degC; });
  const auto& k1 = *hi;
  const auto& k0 = *(hi - 1);
  const double f = (t - k0.temp_degC) / (k1.temp_degC - k0.temp_degC);
  CalibrationKnot out;
  out.temp_degC = t;
  for (size_t a = 0; a < 3; ++a) {
    out.accel_bias_mps2[a] = k0.accel_bias_mps2[a] + f * (k1.accel_bias_mps2[a] - k0.accel_bias_mps2[a]);
    out.accel_gain[a] = k0.accel_gain[a] + f * (k1.accel_gain[a] - k0.accel_gain[a]);
    out.gyro_bias_radps[a] = k0.gyro_bias_radps[a] + f * (k1.gyro_bias_radps[a] - k0.gyro_bias_radps[a]);
  }
  return out;
}

Vec3 ImuCalibration::accel_mps2(const Vec3& s, double temp_degC) const {
  if (std::isnan(temp_degC)) return {kNaN, kNaN, kNaN};
  const CalibrationKnot k = at(temp_degC);
  Vec3 u;
  // Design document eq 2: a_i = (s_i - b_i) / g_i.
  for (size_t a = 0; a < 3; ++a) u[a] = (s[a] - k.accel_bias_mps2[a]) / k.accel_gain[a];
  const auto& c = accel_cross;
  return {u[0] + c[0] * u[1] + c[1] * u[2], u[1] + c[2] * u[2], u[2]};
}

Vec3 ImuCalibration::gyro_radps(const Vec3& s, double temp_degC) const {
  if (std::isnan(temp_degC)) return {kNaN, kNaN, kNaN};
  const CalibrationKnot k = at(temp_degC);
  return {s[0] - k.gyro_bias_radps[0], s[1] - k.gyro_bias_radps[1], s[2] - k.gyro_bias_radps[2]};
}

void CalibrationSet::add(ImuCalibration cal) {
  const uint32_t serial = cal.serial;
  units_[serial] = Unit{std::move(cal), false};
}

const ImuCalibration* CalibrationSet::find(uint32_t serial) const {
  const auto it = units_.find(serial);
  return it == units_.end() ? nullptr : &it->second.cal;
}

CalibratedSample CalibrationSet::apply(const protocol::RecordingRow& row, double temp_degC) {
  CalibratedSample out;
  Vec3 accel, gyro;
  for (size_t a = 0; a < 3; ++a) {
    accel[a] = protocol::accel_raw_to_mps2(row.frame.accel_raw[a]);
    gyro[a] = protocol::gyro_raw_to_radps(row.frame.gyro_raw[a]);
  }
  const uint32_t serial = row.frame.serial;
  const auto it = units_.find(serial);
  if (it == units_.end()) {
    if (!warned_missing_[serial]) {
      warned_missing_[serial] = true;
      if (warn_) warn_("no IMU calibration for serial " + std::to_string(serial) + ": using uncalibrated SI values");
    }
    out.accel_mps2 = accel;
    out.gyro_radps = gyro;
    return out;
  }
  Unit& unit = it->second;
  if (!unit.warned_range && !std::isnan(temp_degC) &&
      (temp_degC < unit.cal.min_degC || temp_degC > unit.cal.max_degC)) {
    unit.warned_range = true;
    if (warn_) {
      char buf[200];
      std::snprintf(
          buf, sizeof buf,
          "serial %u: temperature %.1f degC outside the calibrated range [%.1f, %.1f] degC; using the nearest end",
          serial, temp_degC, unit.cal.min_degC, unit.cal.max_degC);
      warn_(buf);
    }
  }
  out.accel_mps2 = unit.cal.accel_mps2(accel, temp_degC);
  out.gyro_radps = unit.cal.gyro_radps(gyro, temp_degC);
  out.calibrated = true;
  return out;
}

}  // namespace boomsense::calibration
