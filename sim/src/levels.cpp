#include "levels.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "boomsense/sim/deflection.hpp"
#include "boomsense/sim/rng.hpp"
#include "session_io.hpp"

namespace boomsense::sim {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

// Rests of a programme: intervals of at least min_s over which no joint's
// track leaves the pose it started in by more than 0.02 deg (1 mm for the
// extension), in 10 ms steps; the hydraulics' ringing is not in the tracks.
std::vector<std::pair<double, double>> programme_rests(const Scene& scene, double duration_s, double min_s) {
  std::vector<std::pair<double, double>> rests;
  constexpr double kStep = 0.01, kTol_rad = 0.02 * kPi / 180.0, kTol_m = 0.001;
  const auto near = [](const crane::JointState& a, const crane::JointState& b) {
    return std::abs(a.q1_rad - b.q1_rad) < kTol_rad && std::abs(a.q2_rad - b.q2_rad) < kTol_rad &&
           std::abs(a.q3_rad - b.q3_rad) < kTol_rad && std::abs(a.q4_m - b.q4_m) < kTol_m;
  };
  double start = 0.0;
  crane::JointState anchor = scene.joint_tracks(0.0);
  for (double t = kStep;; t += kStep) {
    const bool end = t > duration_s;
    const crane::JointState q = scene.joint_tracks(std::min(t, duration_s));
    if (end || !near(q, anchor)) {
      if (t - kStep - start >= min_s) rests.emplace_back(start, t - kStep);
      if (end) break;
      start = t;
      anchor = q;
    }
  }
  return rests;
}

// What a digital level laid on segment 2 (the main boom, beside unit 4) or 3
// (the outer boom's telescope, beside unit 3) reads at t: the segment's
// direction as the boom bends at that spot, in the world, against the
// horizontal pointing away from the slew axis, positive up (INTERFACES
// section 5). The chassis' tilt is in it (a level knows only gravity), or,
// zeroed on the crane, not.
double level_reading_deg(const Scene& scene, const crane::Kinematics& kin, int segment, double t_s,
                         bool against_gravity) {
  const crane::JointState q = scene.joint_tracks(t_s);
  const auto frames = kin.tip_frames(q);
  const int unit = segment == 2 ? 4 : 3;
  Eigen::Vector3d d_base = segment == 2 ? Eigen::Vector3d(frames[1].linear().col(0))
                                        : Eigen::Vector3d(frames[2].linear().col(1));
  const BoomBending bend = scene.bending(t_s);
  const Eigen::Vector3d p = kin.unit_frame(unit, q, frames).translation();
  d_base = Eigen::AngleAxisd(bend.unit_angle_rad(unit, p), bend.axis_base()) * d_base;
  const auto tilt = scene.chassis_tilt(q);
  const Eigen::Matrix3d R_wb =
      against_gravity ? (Eigen::AngleAxisd(tilt[0], Eigen::Vector3d::UnitX()) *
                         Eigen::AngleAxisd(tilt[1], Eigen::Vector3d::UnitY()))
                            .toRotationMatrix()
                      : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d d = R_wb * d_base;
  Eigen::Vector3d h = R_wb * z.cross(bend.axis_base());  // e_r: horizontal, away from the slew axis
  h = (h - h.dot(z) * z).normalized();
  return std::atan2(d.dot(z), d.dot(h)) * 180.0 / kPi;
}

void write_level_readings(const std::filesystem::path& path, const Scene& scene, const crane::Kinematics& kin,
                          const DatasetParams& ds, const Range& count, uint64_t seed, double duration_s,
                          int64_t epoch_us, std::vector<std::filesystem::path>& files) {
  Rng rng(seed);
  const auto rests = programme_rests(scene, duration_s, 2.0);
  const auto wanted = static_cast<size_t>(std::lround(rng.uniform(count)));
  std::vector<size_t> chosen;
  for (size_t k = 0; k < std::min(wanted, rests.size()); ++k)
    chosen.push_back(wanted >= rests.size() ? k : (k * rests.size() + rests.size() / 2) / wanted);
  io::File f = io::create_new(path, files);
  io::put(f.get(), "time_s,segment,inclination_deg\n");
  for (size_t i : chosen) {
    const auto [a, b] = rests[i];
    const double t = std::min(b - 0.3, a + 1.2 + rng.uniform(0.0, std::max(0.0, b - a - 1.5)));
    for (int segment : {2, 3}) {
      const double deg = level_reading_deg(scene, kin, segment, t, ds.level_against_gravity) +
                         rng.normal(0.0, ds.level_sigma_deg);
      io::put(f.get(), fmt::format("{},{},{:.3f}\n", io::epoch_text(epoch_us + std::llround(t * 1e6)), segment, deg));
    }
  }
  io::finish(f, path);
}

}  // namespace boomsense::sim
