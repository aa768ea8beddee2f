// `boomsense calib imu --calib DIR REC.tsv...` (INTERFACES section 5):
// each recording holds one still pose of any number of units while their
// temperature is swept; writes DIR/imu-<serial>.json per unit
// (docs/calibration.md).
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "boomsense/calibration/fit.hpp"
#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration/preprocess.hpp"
#include "boomsense/calibration_files/imu_calibration_file.hpp"
#include "boomsense/cli/numeric.hpp"
#include "boomsense/protocol/recording.hpp"
#include "command_registry.hpp"

namespace {
namespace cal = boomsense::calibration;
namespace cf = boomsense::calibration_files;
namespace fs = std::filesystem;

struct CalibImuArgs {
  std::string dir;
  std::vector<std::string> files;
  std::string method = "auto", pipeline = "ours";
  size_t window_samples = cal::SmoothingParams{}.window_samples;
  double min_range_degC = 4.0;
  bool no_heldout = false;
  unsigned jobs = 0;  // 0: one per core, at most 4
};

// Runs fn(i) for i in [0, n) on `jobs` threads; the first exception (by
// index, so the message does not depend on timing) is rethrown.
template <typename Fn>
void parallel_for(size_t n, unsigned jobs, Fn fn) {
  std::vector<std::exception_ptr> failure(n);
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i = next++; i < n; i = next++) {
      try {
        fn(i);
      } catch (...) {
        failure[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> threads;
  for (unsigned t = 1; t < jobs && t < n; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  for (auto& e : failure)
    if (e) std::rethrow_exception(e);
}

// `calib` is shared with `calib pose` and `calib impacts`: whoever registers
// first creates it.
CLI::App* calib_group(CLI::App& app) {
  try {
    return app.get_subcommand("calib");
  } catch (const CLI::OptionNotFound&) {
    auto* calib = app.add_subcommand("calib", "Calibrations: imu, pose, impacts");
    calib->require_subcommand(1);
    return calib;
  }
}

void run_calib_imu(const CalibImuArgs& args) {
  cal::SessionOptions options;
  options.min_range_degC = args.min_range_degC;
  options.heldout = !args.no_heldout;
  const bool design_document = args.pipeline == "design-document";
  const std::string method = design_document ? "design-document" : args.method;
  if (method != "auto") {
    options.auto_method = false;
    bool found = false;
    for (auto m : {cal::FitMethod::kDesignDocument, cal::FitMethod::kPerTemperatureRobust, cal::FitMethod::kJoint,
                   cal::FitMethod::kJointCrossAxis})
      if (method == cal::to_string(m)) options.method = m, found = true;
    if (!found)
      throw std::runtime_error("--method " + method +
                               ": unknown (auto, design-document, per-temperature-robust, joint, joint-cross-axis)");
  }
  cal::PreprocessParams pre;
  pre.smoothing.window_samples = design_document ? size_t{20001} : args.window_samples;

  const fs::path dir(args.dir);
  for (const auto& f : args.files)
    if (fs::exists(dir) && fs::equivalent(fs::path(f), dir))
      throw std::runtime_error(f + ": is the calibration directory");

  const unsigned jobs = args.jobs > 0 ? args.jobs : std::max(1u, std::min(4u, std::thread::hardware_concurrency()));

  // Each file is reduced unit by unit right away, so memory holds `jobs` files.
  std::vector<std::map<uint32_t, cal::PoseData>> per_file(args.files.size());
  parallel_for(args.files.size(), jobs, [&](size_t i) {
    const std::string& f = args.files[i];
    // Split while reading (section 3.3.4 "data splitter"); each unit's rows
    // are freed once reduced, so the peak is one file's rows plus one series.
    std::map<uint32_t, std::vector<boomsense::protocol::RecordingRow>> by_serial;
    boomsense::protocol::RecordingReader reader(f);
    while (auto row = reader.next()) by_serial[row->frame.serial].push_back(*row);
    if (by_serial.empty()) throw std::runtime_error(f + ": no data rows");
    for (auto& [serial, unit_rows] : by_serial) {
      const auto series = cal::preprocess_unit(serial, unit_rows, pre);
      std::vector<boomsense::protocol::RecordingRow>().swap(unit_rows);
      if (series.timestamps_manufactured)
        cf::warn_to_stderr(f + ": serial " + std::to_string(serial) + ": no device counter, timestamps manufactured");
      per_file[i].emplace(serial, cal::reduce_pose(series, f));
    }
  });
  std::map<uint32_t, std::vector<cal::PoseData>> poses;
  for (auto& file_poses : per_file)
    for (auto& [serial, pose] : file_poses) poses[serial].push_back(std::move(pose));

  // Units are fitted in parallel, reported in serial order.
  std::vector<std::pair<uint32_t, std::vector<cal::PoseData>>> units(poses.begin(), poses.end());
  std::vector<cal::ImuCalibration> results(units.size());
  std::vector<std::string> unit_error(units.size());
  parallel_for(units.size(), jobs, [&](size_t i) {
    try {
      results[i] =
          cal::calibrate_unit(units[i].first, std::move(units[i].second), args.files, options, cf::warn_to_stderr);
    } catch (const std::runtime_error& e) {
      unit_error[i] = e.what();
    }
  });
  std::vector<std::string> errors;
  for (size_t i = 0; i < units.size(); ++i) {
    const uint32_t serial = units[i].first;
    try {
      if (!unit_error[i].empty()) throw std::runtime_error(unit_error[i]);
      const auto& result = results[i];
      // Created only when there is something to write.
      std::error_code ec;
      fs::create_directories(dir, ec);
      if (!fs::is_directory(dir)) throw std::runtime_error(args.dir + ": cannot create calibration directory");
      const fs::path out = cf::calibration_file_name(dir, serial);
      cf::write_calibration(result, out, std::vector<fs::path>(args.files.begin(), args.files.end()));
      std::printf("serial %u: %zu poses, %.1f..%.1f degC, method %s -> %s\n", serial, result.pose_files.size(),
                  result.min_degC, result.max_degC, result.method.c_str(), out.string().c_str());
      for (const auto& sc : result.scores)
        std::printf("  held out (%zu folds) %-24s |a|-g RMS %.4f m/s^2, gyro RMS %.3f deg/s\n", sc.folds,
                    sc.method.c_str(), sc.heldout_rms_mps2, sc.heldout_gyro_rms_radps * 180.0 / 3.14159265358979323846);
      // The accelerometer's non-orthogonality (the cross-axis terms of C) and
      // how well the poses pin it: what the joint angles are most sensitive to.
      const auto& c = result.accel_cross;
      const auto& s = result.accel_cross_sigma;
      if (result.method == "joint-cross-axis" && s[0] >= 0.0) {
        std::printf("  non-orthogonality cxy %+.1f +- %.1f, cxz %+.1f +- %.1f, cyz %+.1f +- %.1f mrad (jackknife over the "
                    "poses)\n",
                    c[0] * 1e3, s[0] * 1e3, c[1] * 1e3, s[1] * 1e3, c[2] * 1e3, s[2] * 1e3);
        const double worst = std::max({s[0], s[1], s[2]});
        if (worst > 1.5e-3) {
          char msg[320];
          std::snprintf(msg, sizeof msg,
                        "serial %u: non-orthogonality known to +-%.1f mrad only (up to %.2f deg of tilt that changes "
                        "with the attitude): record more oblique poses; calib pose refines it from the drive's rests "
                        "(docs/calibration.md)",
                        serial, worst * 1e3, worst * 180.0 / 3.14159265358979323846);
          cf::warn_to_stderr(msg);
        }
      } else if (result.method == "joint-cross-axis") {
        std::printf("  non-orthogonality cxy %+.1f, cxz %+.1f, cyz %+.1f mrad (uncertainty unknown: no held-out "
                    "folds)\n",
                    c[0] * 1e3, c[1] * 1e3, c[2] * 1e3);
      } else {
        std::printf("  non-orthogonality not fitted (%s: the poses do not pin the cross-axis terms; calib pose "
                    "refines them from the drive's rests)\n",
                    result.method.c_str());
      }
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "boomsense: error: %s\n", e.what());
      errors.push_back(e.what());
    }
  }
  std::fflush(stdout);
  if (!errors.empty())
    throw std::runtime_error(std::to_string(errors.size()) + " of " + std::to_string(poses.size()) +
                             " units not calibrated (first: " + errors.front() + ")");
}

void add_calib_imu_command(CLI::App& app) {
  auto* cmd = calib_group(app)->add_subcommand(
      "imu", "Temperature-dependent IMU calibration from still poses (one pose per recording)");
  auto args = std::make_shared<CalibImuArgs>();
  cmd->add_option("--calib", args->dir, "Directory for the calibration files (created if missing)")->required();
  cmd->add_option("recordings", args->files, "Recordings, one still pose each (6 or more poses)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--method", args->method,
                  "auto (joint, with cross-axis terms if they help held out), design-document, "
                  "per-temperature-robust, joint, joint-cross-axis")
      ->capture_default_str();
  cmd->add_option("--smooth-window", args->window_samples,
                  "Temperature smoothing window in samples (sigma = window/8; the design document's is 20001)")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(3, 10000001));
  cmd->add_option("--min-range", args->min_range_degC, "Smallest temperature range (degC) 6 poses must cover")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0.0, 200.0));
  cmd->add_option("--pipeline", args->pipeline,
                  "ours (default) or design-document: its per-temperature fits with its 20001-sample smoothing")
      ->check(CLI::IsMember({"ours", "design-document"}));
  cmd->add_flag("--no-heldout", args->no_heldout, "Skip the leave-one-pose-out comparison of the methods");
  cmd->add_option("--jobs", args->jobs, "Threads (0: one per core, at most 4)")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0, 256));
  cmd->callback([args] { run_calib_imu(*args); });
}
BOOMSENSE_REGISTER_COMMAND("calib imu", add_calib_imu_command);
}  // namespace
