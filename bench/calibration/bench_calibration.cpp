// Accuracy and speed of the IMU calibration methods on a synthetic session
// with known truth (test/calibration/synthetic_session.hpp).
//
//   bench_calibration [--units 6] [--poses 8] [--rate 100] [--duration 900]
//                     [--bad-pose] [--write DIR]
//
// Prints, per method, the largest error over units and over each unit's
// calibrated range: accel bias (m/s^2), accel gain (%), gyro bias (deg/s),
// plus the leave-one-pose-out |a|-g RMS and the time taken.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "boomsense/calibration/fit.hpp"
#include "boomsense/calibration_files/imu_calibration_file.hpp"
#include "boomsense/cli/parse_error.hpp"
#include "synthetic_session.hpp"

namespace cal = boomsense::calibration;
namespace cf = boomsense::calibration_files;
namespace synth = boomsense::calibration::synth;

namespace {
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

using synth::max_errors;
using Errors = synth::CalibrationErrors;
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"IMU calibration accuracy and speed on a synthetic session"};
  size_t units = 6, poses = 8, window = 20001;
  synth::SessionSpec spec;
  bool bad_pose = false, no_cross = false;
  std::string write_dir;
  app.add_option("--units", units)->capture_default_str();
  app.add_option("--poses", poses)->capture_default_str();
  app.add_option("--rate", spec.rate_hz, "Hz")->capture_default_str();
  app.add_option("--duration", spec.duration_s, "s per pose")->capture_default_str();
  app.add_option("--start", spec.start_degC)->capture_default_str();
  app.add_option("--end", spec.end_degC)->capture_default_str();
  app.add_option("--seed", spec.seed)->capture_default_str();
  app.add_option("--smooth-window", window, "samples")->capture_default_str();
  app.add_flag("--bad-pose", bad_pose, "unit 1 is pressed on (0.3 m/s^2 along gravity) in pose 5");
  app.add_flag("--no-cross", no_cross, "truth without cross-axis terms");
  app.add_option("--write", write_dir, "also write the recordings (pose<k>.tsv) and truth.txt into DIR");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return boomsense::cli::exit_for(app, e, "bench_calibration");  // one line, exit 2
  }

  std::vector<synth::UnitTruth> truth;
  for (size_t u = 0; u < units; ++u)
    truth.push_back(synth::make_truth(1193046 + static_cast<uint32_t>(u), spec.seed, !no_cross));
  const auto dirs = synth::standard_poses(poses);
  cal::PreprocessParams pre;
  pre.smoothing.window_samples = window;

  std::vector<std::vector<cal::PoseData>> reduced(units);
  std::vector<std::string> files;
  double t_generate = 0, t_preprocess = 0;
  if (!write_dir.empty()) std::filesystem::create_directories(write_dir);
  for (size_t p = 0; p < poses; ++p) {
    std::vector<synth::PoseDisturbance> dist;
    if (bad_pose && p == 4) dist = {synth::PoseDisturbance{-1.0, 0.0, {0.0, 0.0, 0.3}}};
    auto t0 = Clock::now();
    const auto rows = synth::generate_pose(spec, truth, dirs[p], p, dist);
    const std::string name = "pose" + std::to_string(p) + ".tsv";
    if (!write_dir.empty()) synth::write_recording(std::filesystem::path(write_dir) / name, rows);
    t_generate += seconds_since(t0);
    files.push_back(name);
    t0 = Clock::now();
    const auto split = cal::split_by_serial(rows);
    for (size_t u = 0; u < units; ++u) {
      const auto series = cal::preprocess_unit(truth[u].serial, split.at(truth[u].serial), pre);
      reduced[u].push_back(cal::reduce_pose(series, name));
    }
    t_preprocess += seconds_since(t0);
  }
  if (!write_dir.empty()) {
    FILE* f = std::fopen((std::filesystem::path(write_dir) / "truth.txt").c_str(), "w");
    for (const auto& t : truth)
      std::fprintf(f, "serial %u b0 %.4f %.4f %.4f g0 %.5f %.5f %.5f cross %.4f %.4f %.4f\n", t.serial, t.b0[0],
                   t.b0[1], t.b0[2], t.g0[0], t.g0[1], t.g0[2], t.cross[0], t.cross[1], t.cross[2]);
    std::fclose(f);
  }
  std::printf(
      "session: %zu units x %zu poses, %.0f Hz, %.0f s per pose (%zu samples per unit and pose), %.0f..%.0f degC%s\n",
      units, poses, spec.rate_hz, spec.duration_s, static_cast<size_t>(spec.rate_hz * spec.duration_s), spec.start_degC,
      spec.end_degC, bad_pose ? ", one bad pose (unit 1193046, pose 4)" : "");
  std::printf("generate %.2f s, preprocess+reduce %.2f s (window %zu samples)\n", t_generate, t_preprocess, window);

  std::printf("\n%-24s %12s %10s %12s %14s %9s\n", "method", "bias m/s^2", "gain %", "gyro deg/s", "heldout m/s^2",
              "fit s");
  for (auto m : {cal::FitMethod::kDesignDocument, cal::FitMethod::kPerTemperatureRobust, cal::FitMethod::kJoint,
                 cal::FitMethod::kJointCrossAxis}) {
    Errors worst;
    double fit_s = 0, heldout2 = 0;
    for (size_t u = 0; u < units; ++u) {
      // The session's range rule (>= 6 poses) via calibrate_unit with this method.
      cal::SessionOptions opt;
      opt.auto_method = false;
      opt.method = m;
      opt.heldout = false;
      auto t0 = Clock::now();
      const auto c = cal::calibrate_unit(truth[u].serial, reduced[u], files, opt, nullptr);
      fit_s += seconds_since(t0);
      const auto e = max_errors(c, truth[u]);
      worst.bias_mps2 = std::max(worst.bias_mps2, e.bias_mps2);
      worst.gain = std::max(worst.gain, e.gain);
      worst.gyro_radps = std::max(worst.gyro_radps, e.gyro_radps);
      const auto s = cal::heldout_score(truth[u].serial, reduced[u], m, c.min_degC, c.max_degC);
      heldout2 += s.heldout_rms_mps2 * s.heldout_rms_mps2;
    }
    std::printf("%-24s %12.4f %10.4f %12.4f %14.4f %9.2f\n", cal::to_string(m), worst.bias_mps2, worst.gain * 100.0,
                worst.gyro_radps * kRadToDeg, std::sqrt(heldout2 / static_cast<double>(units)), fit_s);
  }

  // What `calib imu` does per unit by default: checks, 4 methods held out, auto choice.
  auto t0 = Clock::now();
  Errors worst;
  std::string chosen;
  for (size_t u = 0; u < units; ++u) {
    const auto c = cal::calibrate_unit(truth[u].serial, reduced[u], files, {}, cf::warn_to_stderr);
    const auto e = max_errors(c, truth[u]);
    worst.bias_mps2 = std::max(worst.bias_mps2, e.bias_mps2);
    worst.gain = std::max(worst.gain, e.gain);
    worst.gyro_radps = std::max(worst.gyro_radps, e.gyro_radps);
    chosen += " " + c.method;
  }
  std::printf("%-24s %12.4f %10.4f %12.4f %14s %9.2f\n", "auto (calib imu)", worst.bias_mps2, worst.gain * 100.0,
              worst.gyro_radps * kRadToDeg, "-", seconds_since(t0));
  std::printf("auto chose:%s\n", chosen.c_str());
  return 0;
}
