// Recording rows of a crane that moves exactly as the kinematics says: each
// unit's accelerometer reads its frame's specific force (gravity "up" plus
// the frame's acceleration) and its gyro the frame's angular rate, for the
// joint trajectory given; no noise, no bias, quantised as the MPU-6050 does;
// device clocks run at the cabin clock's rate (counter = time since power-on
// plus a per-unit offset), each frame received `delay_us` after it was
// sampled. For tests that need rows whose right answer is known.
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "boomsense/crane/config.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/protocol/frame.hpp"
#include "boomsense/protocol/recording.hpp"

namespace boomsense::testing {

// Serials 1193046.. for units 1..6, as config/crane.toml.
inline crane::CraneConfig synthetic_crane_config() {
  crane::CraneConfig c;
  for (int u = 1; u <= 6; ++u) c.serial_by_unit[u] = 1193045u + static_cast<uint32_t>(u);
  return c;
}

struct SyntheticCrane {
  crane::Kinematics kinematics;
  crane::CraneConfig config = synthetic_crane_config();
  int64_t epoch_us = 1'700'000'000'000'000;  // cabin time of device counter 0
  int64_t delay_us = 500;                    // frame -> receive stamp
  double rate_hz = 1000.0;

  using Trajectory = std::function<crane::JointState(double t_s)>;

  // The row of `unit` for the sample at t_s (seconds since epoch_us) on the
  // trajectory q_at: specific force f = a + 9.81 z_up and angular rate of the
  // unit's frame, both in that frame, from central differences of the
  // kinematics (step h = 1 ms).
  protocol::RecordingRow row(int unit, double t_s, const Trajectory& q_at) const {
    constexpr double h = 1e-3;
    const Eigen::Isometry3d T0 = kinematics.unit_frame(unit, q_at(t_s - h));
    const Eigen::Isometry3d T1 = kinematics.unit_frame(unit, q_at(t_s));
    const Eigen::Isometry3d T2 = kinematics.unit_frame(unit, q_at(t_s + h));
    const Eigen::Vector3d a_base = (T2.translation() - 2.0 * T1.translation() + T0.translation()) / (h * h);
    const Eigen::AngleAxisd turn(T2.rotation() * T0.rotation().transpose());
    const Eigen::Vector3d w_base = turn.axis() * turn.angle() / (2.0 * h);
    const Eigen::Vector3d f = T1.rotation().transpose() * (a_base + Eigen::Vector3d::UnitZ() * protocol::kGravity_mps2);
    const Eigen::Vector3d gyro = T1.rotation().transpose() * w_base;
    protocol::RecordingRow r;
    r.frame.serial = config.serial_by_unit.at(unit);
    for (int a = 0; a < 3; ++a) {
      r.frame.accel_raw[a] =
          static_cast<int16_t>(std::lround(f[a] / protocol::kGravity_mps2 * protocol::kAccelLsbPerG));
      r.frame.gyro_raw[a] = static_cast<int16_t>(std::lround(gyro[a] * 180.0 / 3.14159265358979323846 * 65.5));
    }
    r.frame.temp_raw = static_cast<int16_t>(std::lround((25.0 - 36.53) * 340.0));
    const auto t_us = static_cast<int64_t>(std::llround(t_s * 1e6));
    r.frame.device_us = static_cast<uint32_t>(t_us + 1'000'000 * unit);
    r.send_time_us = epoch_us + t_us + delay_us / 2;
    r.recv_time_us = epoch_us + t_us + delay_us;
    return r;
  }

  // A unit holding pose q.
  protocol::RecordingRow row(int unit, double t_s, const crane::JointState& q) const {
    return row(unit, t_s, [q](double) { return q; });
  }

  // All units' rows for [0, duration_s), interleaved in sample order.
  std::vector<protocol::RecordingRow> rows(double duration_s, const Trajectory& q_at) const {
    std::vector<protocol::RecordingRow> out;
    const auto n = static_cast<int64_t>(duration_s * rate_hz);
    out.reserve(static_cast<size_t>(n) * 6);
    for (int64_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) / rate_hz;
      for (int unit = 1; unit <= 6; ++unit) out.push_back(row(unit, t, q_at));
    }
    return out;
  }
};

inline void write_recording(const std::filesystem::path& path, const std::vector<protocol::RecordingRow>& rows) {
  std::ofstream out(path);
  out << "# synthetic crane\n";
  for (const auto& r : rows) out << protocol::format_recording_row(r);
}

}  // namespace boomsense::testing
