// `boomsense sim --programme dataset`: one crane's sessions in the layout of
// /work/shared/crane-dev (README there), so that crane_eval.py scores the
// estimator on a crane of our own simulator with the hardware and the drives
// held out.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include <fmt/format.h>

#include "boomsense/sim/deflection.hpp"
#include "boomsense/sim/rng.hpp"
#include "boomsense/sim/scene.hpp"
#include "boomsense/sim/session.hpp"
#include "levels.hpp"
#include "session_io.hpp"

namespace boomsense::sim {
namespace {

using namespace io;

constexpr double kPi = std::numbers::pi;
// Stream ids: serials, epochs and session seeds from (seed, id).
constexpr uint64_t kStreamSerials = 4000, kStreamEpochs = 4100, kStreamSessions = 4200, kStreamPoses = 4300,
                   kStreamFormat = 4400, kStreamReference = 4500, kStreamCoverage = 4600, kStreamLevels = 4700;

// A row as INTERFACES section 2 allows it: padded (the client's format) or
// plain tab-separated (recordings made elsewhere).
std::string plain_row(const protocol::RecordingRow& r) {
  const auto& f = r.frame;
  return fmt::format("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n", f.accel_raw[0], f.accel_raw[1],
                     f.accel_raw[2], f.gyro_raw[0], f.gyro_raw[1], f.gyro_raw[2], f.temp_raw, f.serial,
                     r.send_time_us / 1000000, r.send_time_us % 1000000, r.recv_time_us / 1000000,
                     r.recv_time_us % 1000000, f.device_us);
}

struct RecordingStyle {
  bool padded = true;
  bool header = true;
};

uint64_t write_styled(const std::filesystem::path& path, RecordingGenerator& gen, const std::string& header,
                      const RecordingStyle& style, std::vector<std::filesystem::path>& files) {
  File f = create_new(path, files);
  if (style.header) put(f.get(), header);
  protocol::RecordingRow row;
  uint64_t n = 0;
  while (gen.next(row)) {
    put(f.get(), style.padded ? protocol::format_recording_row(row) : plain_row(row));
    ++n;
  }
  finish(f, path);
  return n;
}

// Orientation of a unit in the fixture for pose k: each unit goes through
// the six faces up in its own order, then two tilted poses.
Eigen::Matrix3d fixture_rotation(int face, Rng& rng) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  switch (face) {
    case 0: return Eigen::Matrix3d::Identity();
    case 1: return AngleAxisd(kPi, Vector3d::UnitX()).toRotationMatrix();
    case 2: return AngleAxisd(-kPi / 2, Vector3d::UnitY()).toRotationMatrix();
    case 3: return AngleAxisd(kPi / 2, Vector3d::UnitY()).toRotationMatrix();
    case 4: return AngleAxisd(kPi / 2, Vector3d::UnitX()).toRotationMatrix();
    case 5: return AngleAxisd(-kPi / 2, Vector3d::UnitX()).toRotationMatrix();
    default: {
      Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
      return q.normalized().toRotationMatrix();
    }
  }
}

std::string kind_of(const std::string& sim_kind) {
  if (sim_kind == "boom-strike") return "impact";
  if (sim_kind == "marker") return "marker";
  return "bait";
}

struct Session {
  std::string name;
  uint64_t seed = 0;
  int64_t epoch_us = 0;
  SimParams params;
};

void write_truth_joints(const std::filesystem::path& path, Scene& scene, double duration_s, int64_t epoch_us,
                        std::vector<std::filesystem::path>& files) {
  File f = create_new(path, files);
  put(f.get(), "time_s,q1,q2,q3,q4\n");
  const auto n = static_cast<int64_t>(std::floor(duration_s * 1000.0));
  for (int64_t j = 0; j <= n; ++j) {
    const auto q = scene.joint_tracks(static_cast<double>(j) * 1e-3);
    put(f.get(), fmt::format("{},{:.8f},{:.8f},{:.8f},{:.6f}\n", epoch_text(epoch_us + j * 1000), q.q1_rad, q.q2_rad,
                             q.q3_rad, q.q4_m));
  }
  finish(f, path);
}

// A hurried operator's calibration drive: lift and transfer each within a
// drawn share of their working range, at a drawn place in it.
void narrow_calibration_ranges(SimParams& p, Rng& rng) {
  auto& m = p.motion;
  const auto narrow = [&](double& lo, double& hi) {
    const double width = rng.uniform(p.dataset.cal_drive_range_share) * (hi - lo);
    const double start = rng.uniform(lo, hi - width);
    lo = start;
    hi = start + width;
  };
  narrow(m.q2_min_deg, m.q2_max_deg);
  narrow(m.q3_min_deg, m.q3_max_deg);
}

}  // namespace

SessionSummary run_dataset(const SimParams& base, const crane::CraneConfig& crane_in, const SessionOptions& o,
                           uint64_t hardware_seed) {
  SessionSummary sum;
  SimParams params = base;
  params.session.hardware_seed = hardware_seed;
  const auto& ds = params.dataset;
  const std::filesystem::path root = o.out_dir;
  prepare_dir(root);
  for (const char* sub : {"calib", "motion", "impacts"}) prepare_dir(root / sub);

  // The crane's own serials (24 bit, distinct, non-zero); the spare's too.
  crane::CraneConfig crane = crane_in;
  std::vector<uint32_t> serials;
  {
    Rng rng(stream_seed(hardware_seed, kStreamSerials));
    std::set<uint32_t> used;
    while (serials.size() < 7) {
      const auto s = static_cast<uint32_t>(rng.next_u64() >> 40);
      if (s != 0 && used.insert(s).second) serials.push_back(s);
    }
    crane.serial_by_unit.clear();
    for (int u = 1; u <= 6; ++u) crane.serial_by_unit[u] = serials[static_cast<size_t>(u - 1)];
  }
  {
    const auto path = root / "crane.toml";
    File f = create_new(path, sum.files);
    put(f.get(), fmt::format("# crane under test (boomsense sim dataset: hardware seed {}, seed {})\n[units]\n",
                             hardware_seed, o.seed));
    for (const auto& [u, s] : crane.serial_by_unit) put(f.get(), fmt::format("{} = {}\n", u, s));
    finish(f, path);
  }

  // Sessions: the calibration poses first, days later the drives, then the
  // strike sessions, each after its own power-on and in its own weather.
  Rng epochs(stream_seed(o.seed, kStreamEpochs));
  const double day = 86400.0;
  const double t_calib = params.session.start_epoch_s + std::floor(epochs.uniform(0.0, 300.0)) * day +
                         std::floor(epochs.uniform(6.0 * 3600.0, 16.0 * 3600.0));
  const double t_motion =
      t_calib + std::floor(epochs.uniform(1.0, 10.0)) * day + std::floor(epochs.uniform(0.0, 3600.0));
  const double t_motion_eval = t_motion + ds.cal_drive_s + std::floor(epochs.uniform(600.0, 3600.0));
  const double t_impacts = t_motion_eval + ds.eval_drive_s + std::floor(epochs.uniform(1800.0, 7200.0));
  auto session = [&](const std::string& name, uint64_t id, double epoch_s) {
    Session s;
    s.name = name;
    s.seed = stream_seed(o.seed, kStreamSessions + id);
    s.epoch_us = static_cast<int64_t>(std::llround(epoch_s * 1e6));
    s.params = params;
    Rng weather(stream_seed(s.seed, 1));
    s.params.thermal.ambient_degC = weather.uniform(ds.session_ambient_degC);
    return s;
  };
  const crane::Kinematics kin(crane.geometry);
  Rng style_rng(stream_seed(o.seed, kStreamFormat));
  auto style = [&]() { return RecordingStyle{style_rng.chance(0.5), style_rng.chance(0.7)}; };
  auto header = [&](const std::string& what) {
    return fmt::format("# boomsense sim dataset recording: {} (hardware seed {}, seed {})\n", what, hardware_seed,
                       o.seed);
  };

  // Calibration: eight still poses, the units warming from below 0 degC;
  // every unit in its own orientation (each face up once, then two tilted).
  {
    const Session s = session("calibration", 0, t_calib);
    Hardware hw = draw_hardware(s.params, crane, s.seed);
    if (ds.spare_unit) hw.spares.push_back(draw_spare_unit(s.params, 7, serials[6], s.seed));
    const size_t n_units = 6 + hw.spares.size();
    Rng rng(stream_seed(s.seed, kStreamPoses));
    std::vector<std::array<int, 8>> faces(n_units);
    for (auto& f : faces) {
      f = {0, 1, 2, 3, 4, 5, 6, 7};
      for (size_t i = 6; i > 1; --i)
        std::swap(f[i - 1], f[std::min(static_cast<size_t>(rng.uniform() * static_cast<double>(i)), i - 1)]);
    }
    const double pose_s = o.duration_s > 0 ? o.duration_s : ds.pose_s;
    for (int k = 0; k < 8; ++k) {
      std::vector<Eigen::Matrix3d> R(n_units);
      std::vector<ThermalModel> thermal(n_units);
      for (size_t u = 0; u < n_units; ++u) {
        const Eigen::Vector3d askew(rng.normal(0.0, 0.02), rng.normal(0.0, 0.02), rng.normal(0.0, 0.02));
        R[u] = fixture_rotation(faces[u][static_cast<size_t>(k)], rng) *
               Eigen::AngleAxisd(askew.norm(), askew.normalized()).toRotationMatrix();
        ThermalModel& t = thermal[u];
        t.start_degC = rng.uniform(ds.pose_start_degC);
        const double end = rng.uniform(ds.pose_end_degC);
        t.settle_degC = end + 10.0;
        t.time_constant_s = pose_s / std::log((t.start_degC - t.settle_degC) / (end - t.settle_degC));
      }
      StillSource source(R, thermal, s.params.session.gravity_mps2);
      const double t0 = static_cast<double>(k) * (pose_s + 60.0);
      RecordingGenerator gen(s.params, hw, source, s.seed, t0, pose_s, s.epoch_us + std::llround(t0 * 1e6));
      sum.frames += write_styled(root / "calib" / fmt::format("pose_{}.tsv", k + 1), gen,
                                 header(fmt::format("calibration pose {} of 8", k + 1)), style(), sum.files);
      sum.lost += gen.frames_lost();
    }
  }

  // Drives: the calibration drive and another for evaluation, each with its
  // ECU log and the true joints.
  auto drive = [&](const std::string& name, uint64_t id, double epoch_s, double duration_s, bool calibration) {
    Session s = session(name, id, epoch_s);
    if (calibration) {
      Rng coverage(stream_seed(s.seed, kStreamCoverage));
      narrow_calibration_ranges(s.params, coverage);
      // The calibration procedure (docs/pose.md) pauses after the motions;
      // crane-dev's drive rests seven times in 140 s.
      s.params.motion.pause_share = std::max(s.params.motion.pause_share, ds.cal_drive_pause_share);
      s.params.motion.joint_step_scale = ds.cal_drive_step_scale;
    }
    const Programme prog = build_programme(ProgrammeKind::kDrive, s.params, kin, s.seed, duration_s);
    Scene scene(kin, s.params, prog, s.seed);
    const Hardware hw = draw_hardware(s.params, crane, s.seed);
    {
      RecordingGenerator gen(s.params, hw, scene, s.seed, 0.0, prog.duration_s, s.epoch_us);
      sum.frames += write_styled(root / "motion" / (name + ".tsv"), gen, header(name + " drive"), style(), sum.files);
      sum.lost += gen.frames_lost();
    }
    write_can_log(root / "motion" / (name + "_can.log"), scene, s.params, stream_seed(s.seed, 2), prog.duration_s,
                  s.epoch_us, sum.files);
    write_truth_joints(root / "motion" / (name + "_truth.csv"), scene, prog.duration_s, s.epoch_us, sum.files);
    const Range& level_count = calibration ? ds.level_rests : ds.work_level_rests;
    if (calibration || level_count[1] > 0.0)
      write_level_readings(root / "motion" / (name + "_levels.csv"), scene, kin, ds, level_count,
                           stream_seed(s.seed, kStreamLevels), prog.duration_s, s.epoch_us, sum.files);
    sum.duration_s += prog.duration_s;
  };
  // The hardware's truth, for diagnosis only (no tool reads it: as for a
  // real crane, the estimator never sees it): each unit's clamp and
  // accelerometer and gyro gains, the ECU's delay.
  {
    const Session s = session("hardware", 1, t_motion);
    const CraneInstance inst = draw_crane_instance(s.params, hardware_seed);
    const Hardware hw = draw_hardware(s.params, crane, s.seed);
    const auto path = root / "hardware_truth.json";
    File f = create_new(path, sum.files);
    put(f.get(), "{\n  \"note\": \"boomsense sim: the true hardware, for diagnosis; not an input of any command\",\n");
    put(f.get(), fmt::format("  \"ecu_processing_delay_s\": {:.4f}, \"ecu_filter_s\": {:.4f},\n  \"units\": {{\n",
                             inst.ecu.processing_delay_s, inst.ecu.filter_time_constant_s));
    for (int u = 1; u <= 6; ++u) {
      const auto& m = inst.mounting[static_cast<size_t>(u - 1)];
      const auto& e = hw.units[static_cast<size_t>(u - 1)].errors;
      const auto matrix = [](const Eigen::Matrix3d& g) {
        return fmt::format("[[{:.5f}, {:.5f}, {:.5f}], [{:.5f}, {:.5f}, {:.5f}], [{:.5f}, {:.5f}, {:.5f}]]", g(0, 0),
                           g(0, 1), g(0, 2), g(1, 0), g(1, 1), g(1, 2), g(2, 0), g(2, 1), g(2, 2));
      };
      put(f.get(),
          fmt::format("    \"{}\": {{\"offset_m\": [{:.4f}, {:.4f}, {:.4f}], \"angles_deg\": [{:.3f}, {:.3f}, {:.3f}], "
                      "\"accel_gain\": {}, \"gyro_gain\": {}}}{}\n",
                      u, m.offset_m.x(), m.offset_m.y(), m.offset_m.z(), m.angles_rad[0] * 180 / kPi,
                      m.angles_rad[1] * 180 / kPi, m.angles_rad[2] * 180 / kPi, matrix(e.accel_gain),
                      matrix(e.gyro_gain), u < 6 ? "," : ""));
    }
    put(f.get(), "  }\n}\n");
    finish(f, path);
  }
  drive("cal", 1, t_motion, ds.cal_drive_s, true);
  drive("eval", 2, t_motion_eval, ds.eval_drive_s, false);

  // Strike sessions without an ECU log (as crane-dev's): what the operator
  // noted (_ref.csv) and the truth with markers and baits (_truth.csv).
  double t_next = t_impacts;
  auto strikes = [&](const std::string& name, uint64_t id) {
    const Session s = session(name, id, t_next);
    const Programme prog = build_programme(ProgrammeKind::kImpacts, s.params, kin, s.seed, 0.0);
    Scene scene(kin, s.params, prog, s.seed);
    const Hardware hw = draw_hardware(s.params, crane, s.seed);
    {
      RecordingGenerator gen(s.params, hw, scene, s.seed, 0.0, prog.duration_s, s.epoch_us);
      sum.frames +=
          write_styled(root / "impacts" / (name + ".tsv"), gen, header(name + " strike session"), style(), sum.files);
      sum.lost += gen.frames_lost();
    }
    auto epoch = [&](double t) { return epoch_text(s.epoch_us + std::llround(t * 1e6)); };
    {
      const auto path = root / "impacts" / (name + "_truth.csv");
      File f = create_new(path, sum.files);
      put(f.get(), "time_s,span,position,kind,path_m,q4_m,moving,strength_ms2\n");
      for (const auto& it : scene.impacts()) {
        put(f.get(),
            fmt::format("{},{},{:.6f},{},{:.4f},{:.4f},{},{:.2f}\n", epoch(it.impact.t_s), it.span, it.position,
                        kind_of(it.impact.kind), it.impact.arc_m, it.q4_m, it.moving ? 1 : 0, it.impact.peak_mps2));
      }
      finish(f, path);
    }
    {
      const auto path = root / "impacts" / (name + "_ref.csv");
      File f = create_new(path, sum.files);
      put(f.get(), "time_s,span,position\n");
      Rng rng(stream_seed(s.seed, kStreamReference));
      for (const auto& it : scene.impacts()) {
        if (kind_of(it.impact.kind) != "impact") continue;
        const double dt =
            std::clamp(rng.normal(0.0, ds.reference_time_sigma_s), -ds.reference_time_max_s, ds.reference_time_max_s);
        const auto arcs = scene.true_unit_arcs(scene.joint_tracks(it.impact.t_s));
        const double len = arcs[static_cast<size_t>(it.span)] - arcs[static_cast<size_t>(it.span - 1)];
        const double noise = rng.normal(0.0, ds.reference_position_sigma_m);
        const double pos = len > 0 ? std::clamp(it.position + noise / len, 0.0, 1.0) : it.position;
        put(f.get(), fmt::format("{},{},{:.4f}\n", epoch(it.impact.t_s + dt), it.span, pos));
      }
      finish(f, path);
    }
    sum.impacts += scene.impacts().size();
    sum.duration_s += prog.duration_s;
    t_next += prog.duration_s + std::floor(epochs.uniform(600.0, 2400.0));
  };
  strikes("cal", 3);
  strikes("eval", 4);
  return sum;
}

}  // namespace boomsense::sim
