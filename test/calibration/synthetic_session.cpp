#include "synthetic_session.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>

namespace boomsense::calibration::synth {
namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

int16_t to_int16(double v) { return static_cast<int16_t>(std::clamp(std::lround(v), -32768L, 32767L)); }
}  // namespace

Vec3 UnitTruth::bias_mps2(double t) const {
  const double d = t - 20.0;
  return {b0[0] + b1[0] * d + b2[0] * d * d, b0[1] + b1[1] * d + b2[1] * d * d, b0[2] + b1[2] * d + b2[2] * d * d};
}
Vec3 UnitTruth::gain(double t) const {
  const double d = t - 20.0;
  return {g0[0] + g1[0] * d, g0[1] + g1[1] * d, g0[2] + g1[2] * d};
}
Vec3 UnitTruth::gyro_bias_radps(double t) const {
  const double d = t - 20.0;
  return {gb0[0] + gb1[0] * d + gb2[0] * d * d, gb0[1] + gb1[1] * d + gb2[1] * d * d,
          gb0[2] + gb1[2] * d + gb2[2] * d * d};
}

UnitTruth make_truth(uint32_t serial, uint64_t seed, bool with_cross_axis) {
  std::mt19937_64 rng(seed * 7919u + serial);
  auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  UnitTruth t;
  t.serial = serial;
  for (size_t a = 0; a < 3; ++a) {
    // Magnitudes after the design document (4.1: biases up to 2 m/s^2 over
    // the range) and MPU-6050 datasheet tolerances (gain +-3 %, gyro +-20 deg/s
    // zero-rate output, ~0.03 deg/s/degC drift).
    t.b0[a] = u(-0.6, 0.6);
    t.b1[a] = u(-0.015, 0.015);
    t.b2[a] = u(-4e-4, 4e-4);
    t.g0[a] = 1.0 + u(-0.02, 0.02);
    t.g1[a] = u(-1.5e-4, 1.5e-4);
    t.gb0[a] = u(-3.0, 3.0) * kDegToRad;
    t.gb1[a] = u(-0.03, 0.03) * kDegToRad;
    t.gb2[a] = u(-5e-4, 5e-4) * kDegToRad;
    t.cross[a] = with_cross_axis ? u(-0.004, 0.004) : 0.0;
  }
  t.temp_offset_degC = u(-1.0, 1.0);
  return t;
}

std::vector<Vec3> standard_poses(size_t count) {
  const double s = 1.0 / std::sqrt(3.0);
  const std::vector<Vec3> all = {{1, 0, 0}, {-1, 0, 0},  {0, 1, 0},   {0, -1, 0},  {0, 0, 1},  {0, 0, -1},
                                 {s, s, s}, {-s, s, -s}, {s, -s, -s}, {-s, -s, s}, {s, s, -s}, {-s, -s, -s}};
  if (count > all.size()) throw std::invalid_argument("at most 12 standard poses");
  return {all.begin(), all.begin() + static_cast<std::ptrdiff_t>(count)};
}

std::vector<protocol::RecordingRow> generate_pose(const SessionSpec& spec, const std::vector<UnitTruth>& units,
                                                  const Vec3& dir, size_t pose_index,
                                                  const std::vector<PoseDisturbance>& disturbance) {
  const auto n = static_cast<size_t>(spec.duration_s * spec.rate_hz);
  std::vector<protocol::RecordingRow> rows;
  rows.reserve(n * units.size());
  std::mt19937_64 rng(spec.seed * 1000003u + pose_index);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double tau_s = spec.duration_s / 2.0;
  const double norm_f = 1.0 - std::exp(-spec.duration_s / tau_s);
  for (size_t i = 0; i < n; ++i) {
    const double t_s = static_cast<double>(i) / spec.rate_hz;
    // Heating curve: fast at first, slowing down (monotone).
    const double temp_base =
        spec.start_degC + (spec.end_degC - spec.start_degC) * (1.0 - std::exp(-t_s / tau_s)) / norm_f;
    for (size_t u = 0; u < units.size(); ++u) {
      const UnitTruth& tr = units[u];
      const PoseDisturbance dist = u < disturbance.size() ? disturbance[u] : PoseDisturbance{};
      const double temp = temp_base + tr.temp_offset_degC;
      Vec3 a = {dir[0] * protocol::kGravity_mps2, dir[1] * protocol::kGravity_mps2, dir[2] * protocol::kGravity_mps2};
      if (dist.move_at_s >= 0.0 && t_s >= dist.move_at_s) {
        const double c = std::cos(dist.move_deg * kDegToRad), s = std::sin(dist.move_deg * kDegToRad);
        a = {a[0], c * a[1] - s * a[2], s * a[1] + c * a[2]};
      }
      // s = g .* (C^-1 a) + b; C^-1 of [1 p q; 0 1 r; 0 0 1] is [1 -p pr-q; 0 1 -r; 0 0 1].
      const double p = tr.cross[0], q = tr.cross[1], r = tr.cross[2];
      const Vec3 v = {a[0] - p * a[1] + (p * r - q) * a[2], a[1] - r * a[2], a[2]};
      const Vec3 b = tr.bias_mps2(temp), g = tr.gain(temp), bg = tr.gyro_bias_radps(temp);
      protocol::RecordingRow row;
      row.frame.serial = tr.serial;
      for (size_t k = 0; k < 3; ++k) {
        const double s_mps2 = g[k] * v[k] + b[k] + dist.accel_offset_mps2[k] + spec.accel_noise_mps2 * normal(rng);
        row.frame.accel_raw[k] = to_int16(s_mps2 / protocol::kGravity_mps2 * protocol::kAccelLsbPerG);
        const double w_radps = bg[k] + spec.gyro_noise_radps * normal(rng);
        row.frame.gyro_raw[k] = to_int16(w_radps / kDegToRad * protocol::kGyroLsbPerDegps);
      }
      const double temp_meas = temp + spec.temp_noise_degC * normal(rng);
      row.frame.temp_raw = to_int16((temp_meas - protocol::kTempOffsetDegC) * protocol::kTempLsbPerDegC);
      const auto t_us = static_cast<int64_t>(std::llround(t_s * 1e6));
      row.frame.device_us =
          static_cast<uint32_t>(spec.counter_start_us + static_cast<uint32_t>(t_us) + 1000u * static_cast<uint32_t>(u));
      row.send_time_us = spec.epoch_us + static_cast<int64_t>(pose_index) * 3600000000LL + t_us + 200;
      row.recv_time_us = row.send_time_us + 350;
      rows.push_back(row);
    }
  }
  return rows;
}

void write_recording(const std::filesystem::path& path, const std::vector<protocol::RecordingRow>& rows) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot create");
  out << "# synthetic calibration pose (test/calibration/synthetic_session.cpp)\n";
  out << "# ax ay az gx gy gz temp serial send_s send_us recv_s recv_us usec\n";
  for (const auto& r : rows) out << protocol::format_recording_row(r);
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

CalibrationErrors max_errors(const ImuCalibration& c, const UnitTruth& t) {
  CalibrationErrors e;
  for (double temp = c.min_degC; temp <= c.max_degC + 1e-9; temp += 0.25) {
    const auto k = c.at(temp);
    const auto b = t.bias_mps2(temp), g = t.gain(temp), bg = t.gyro_bias_radps(temp);
    for (size_t a = 0; a < 3; ++a) {
      e.bias_mps2 = std::max(e.bias_mps2, std::abs(k.accel_bias_mps2[a] - b[a]));
      e.gain = std::max(e.gain, std::abs(k.accel_gain[a] / g[a] - 1.0));
      e.gyro_radps = std::max(e.gyro_radps, std::abs(k.gyro_bias_radps[a] - bg[a]));
    }
  }
  return e;
}

}  // namespace boomsense::calibration::synth
