// Diagnostics for the joint-angle work (docs/performance.md, pose): runs a
// recording through the pipeline as `replay` (or as calib pose's second pass
// with --calibrating) and writes, per output-grid point, what the estimator
// saw: the units' gammas, up vectors, the mean calibrated accelerometer and
// gyro of each unit over the grid interval, the slew rate and the angles.
//
//   bench_pose_dump --config CRANE.toml --calib DIR [--can CAN.log] [--calibrating] REC.tsv OUT.csv
//
// A benchmark helper: not a product command, its columns may change.
#include <CLI/CLI.hpp>

#include <array>
#include <cstdio>
#include <fstream>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/cli/parse_error.hpp"
#include "boomsense/offline/replay.hpp"

namespace bp = boomsense::pipeline;
namespace cf = boomsense::calibration_files;

int main(int argc, char** argv) {
  CLI::App app{"per-grid-point dump of the pipeline (benchmark helper)"};
  std::string config, calib, can, recording, out;
  bool calibrating = false;
  app.add_option("--config", config)->required();
  app.add_option("--calib", calib)->required();
  app.add_option("--can", can);
  app.add_flag("--calibrating", calibrating, "pose.json's gyro corrections only, the reference drives the compensation");
  app.add_option("recording", recording)->required();
  app.add_option("out", out)->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return boomsense::cli::exit_for(app, e, "bench_pose_dump");  // one line, exit 2
  }
  try {
    auto in = cf::load_pipeline_inputs(config, calib, {true, false});
    std::optional<boomsense::can::ReferenceLog> ref;
    if (!can.empty()) ref = boomsense::can::load_reference_log(can, boomsense::can::load_reference_layout(config));
    if (calibrating && in.pose) in.pose->angles_fitted = false;
    auto params = boomsense::offline::offline_pipeline_params(boomsense::offline::AttitudeVariant::kCrane, true);
    params.detect_impacts = false;
    bp::Pipeline pipe(in.crane, in.imu, in.pose, std::nullopt, params);
    struct Acc {
      Eigen::Vector3d a = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
      int n = 0;
    };
    std::array<Acc, 7> acc{};
    pipe.on_unit_sample = [&](int unit, double, const Eigen::Vector3d& a, const Eigen::Vector3d& w) {
      if (unit < 1 || unit > 6) return;
      acc[static_cast<size_t>(unit)].a += a;
      acc[static_cast<size_t>(unit)].w += w;
      ++acc[static_cast<size_t>(unit)].n;
    };
    std::ofstream f(out);
    f << "t_s,q2_deg,q3_deg,slew_rate_dps,still";
    for (int k = 2; k <= 5; ++k) f << ",g" << k << "_deg";
    for (int k = 2; k <= 5; ++k) f << ",up" << k << "x,up" << k << "y,up" << k << "z";
    for (int k = 2; k <= 5; ++k)
      f << ",a" << k << "x,a" << k << "y,a" << k << "z,w" << k << "x,w" << k << "y,w" << k << "z,n" << k;
    for (int k = 2; k <= 5; ++k) f << ",T" << k;
    f << "\n";
    constexpr double kDeg = 180.0 / 3.14159265358979323846;
    pipe.on_angles = [&](const bp::AngleOutput& o) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.6f", o.t_s);
      f << buf << ',' << o.q2_rad * kDeg << ',' << o.q3_rad * kDeg << ',' << o.q1_rate_radps * kDeg << ','
        << (o.still ? 1 : 0);
      for (int k = 2; k <= 5; ++k) f << ',' << (o.gamma_valid[static_cast<size_t>(k)] ? o.gamma_rad[static_cast<size_t>(k)] * kDeg : 0.0);
      for (int k = 2; k <= 5; ++k) {
        const Eigen::Vector3d up = pipe.unit(k).up;
        f << ',' << up.x() << ',' << up.y() << ',' << up.z();
      }
      for (int k = 2; k <= 5; ++k) {
        auto& s = acc[static_cast<size_t>(k)];
        const double n = s.n > 0 ? s.n : 1;
        f << ',' << s.a.x() / n << ',' << s.a.y() / n << ',' << s.a.z() / n << ',' << s.w.x() / n << ','
          << s.w.y() / n << ',' << s.w.z() / n << ',' << s.n;
        s = Acc{};
      }
      for (int k = 2; k <= 5; ++k) f << ',' << pipe.unit(k).temp_degC;
      f << '\n';
    };
    boomsense::offline::replay_recording(pipe, recording, ref ? &ref->series : nullptr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_pose_dump: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
