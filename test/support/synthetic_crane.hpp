// Recording rows of a crane that does exactly what the kinematics says: each
// unit's accelerometer reads gravity (1 g, "up") in its own frame for the
// joint state at the sample time, plus the slew's rigid-body acceleration
// when slewing; the gyros read the slew rate about the slew axis; no noise,
// no bias, device clocks equal to the cabin clock (counter = time since
// power-on, received `delay_us` later). For tests that need rows whose
// right answer is known.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <fstream>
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

  // The row of `unit` for the sample at t_s (seconds since epoch_us) in
  // state q, slewing at q1_rate_radps.
  protocol::RecordingRow row(int unit, double t_s, const crane::JointState& q, double q1_rate_radps = 0.0) const {
    const Eigen::Isometry3d T = kinematics.unit_frame(unit, q);
    // Specific force f = a - g with g = -9.81 z: at rest +9.81 z (up), in the unit frame.
    Eigen::Vector3d f_base = Eigen::Vector3d::UnitZ() * protocol::kGravity_mps2;
    const Eigen::Vector3d w(0, 0, q1_rate_radps);
    const Eigen::Vector3d p = T.translation();
    if (unit != 6) f_base += w.cross(w.cross(Eigen::Vector3d(p.x(), p.y(), 0.0)));
    const Eigen::Vector3d f = T.rotation().transpose() * f_base;
    const Eigen::Vector3d gyro = unit == 6 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(T.rotation().transpose() * w);
    protocol::RecordingRow r;
    r.frame.serial = config.serial_by_unit.at(unit);
    for (int a = 0; a < 3; ++a) {
      r.frame.accel_raw[a] = static_cast<int16_t>(std::lround(f[a] / protocol::kGravity_mps2 * protocol::kAccelLsbPerG));
      r.frame.gyro_raw[a] = static_cast<int16_t>(std::lround(gyro[a] * 180.0 / 3.14159265358979323846 * 65.5));
    }
    r.frame.temp_raw = static_cast<int16_t>(std::lround((25.0 - 36.53) * 340.0));
    const auto t_us = static_cast<int64_t>(std::llround(t_s * 1e6));
    r.frame.device_us = static_cast<uint32_t>(t_us + 1'000'000 * unit);
    r.send_time_us = epoch_us + t_us + delay_us / 2;
    r.recv_time_us = epoch_us + t_us + delay_us;
    return r;
  }

  // All units' rows for [0, duration_s), interleaved in sample order, the
  // state from q_at(t) (and its slew rate from a central difference).
  std::vector<protocol::RecordingRow> rows(double duration_s,
                                           const std::function<crane::JointState(double)>& q_at) const {
    std::vector<protocol::RecordingRow> out;
    const auto n = static_cast<int64_t>(duration_s * rate_hz);
    for (int64_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) / rate_hz;
      const crane::JointState q = q_at(t);
      const double rate = (q_at(t + 1e-4).q1_rad - q_at(t - 1e-4).q1_rad) / 2e-4;
      for (int unit = 1; unit <= 6; ++unit) out.push_back(row(unit, t, q, rate));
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
