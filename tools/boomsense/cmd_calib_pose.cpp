// `boomsense calib pose --config CRANE.toml --calib DIR --can CAN.log REC.tsv`
// (INTERFACES section 5): the joint-angle calibration (design document
// section 4.3.2, eqs. 5 and 6) from a motion recording and the ECU reference.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <limits>
#include <stdexcept>

#include "command_registry.hpp"
#include "boomsense/timing/error_stats.hpp"
#include "offline.hpp"

namespace {

namespace bt = boomsense::tool;
namespace bp = boomsense::pipeline;
namespace pose = boomsense::pose;

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr size_t kMinStillSamples = 50;  // 0.5 s of rest at the 100 Hz grid

struct Args {
  bool no_slew_compensation = false;
  std::string attitude = "improved";
  std::string config, calib, can, recording, method = "robust";
  double still_travel_deg = 0.1;  // a joint moving less than this over the still window counts as still
  double settle_s = 1.5;          // still this long before a sample counts
};

void run(const Args& a) {
  const bt::OfflineInputs in = bt::load_offline_inputs(a.config, a.calib, {false, false});
  const boomsense::can::ReferenceLog ref = bt::load_reference_or_throw(a.can);
  bp::PipelineParams params;
  params.compensate_slew = !a.no_slew_compensation;
  if (a.attitude == "paper") params.attitude = boomsense::attitude::paper_params();
  if (a.attitude == "broad") params.attitude = boomsense::attitude::improved_params();
  params.detect_impacts = false;
  // Pass 1: each unit's gyro against the ECU's joints (gyro_axes.hpp): the
  // gyro integrated over 0.25 s windows against how far the ECU says the
  // joints turned meanwhile; the ECU's latency is whichever of a few
  // candidates fits the gyros best.
  constexpr double kWindow_s = 0.25;
  const std::array<double, 4> lags_s{0.0, 0.005, 0.01, 0.02};
  std::array<std::array<std::optional<pose::GyroAxisFit>, 7>, 4> fits;
  for (auto& per_lag : fits)
    for (int k = 2; k <= 5; ++k) per_lag[static_cast<size_t>(k)].emplace(k != 5);
  struct Window {
    bool open = false;
    double start_s = 0, last_s = 0;
    Eigen::Vector3d integral = Eigen::Vector3d::Zero();
  };
  std::array<Window, 7> windows{};
  const auto close_window = [&](int unit, const Window& w) {
    const double length = w.last_s - w.start_s;
    if (length < 0.5 * kWindow_s) return;
    for (size_t l = 0; l < lags_s.size(); ++l) {
      const auto at = [&](double t) { return ref.at(static_cast<int64_t>(std::llround((t - lags_s[l]) * 1e6))); };
      const auto q0 = at(w.start_s), q1 = at(w.last_s);
      if (!q0 || !q1) continue;
      // unit 4 rides the lift; units 2 and 3 the lift and the transfer (parallel axes)
      const double joint = unit == 4 ? q1->q2_rad - q0->q2_rad : (q1->q2_rad + q1->q3_rad) - (q0->q2_rad + q0->q3_rad);
      fits[l][static_cast<size_t>(unit)]->add(w.integral, joint, pose::wrap_angle(q1->q1_rad - q0->q1_rad), length);
    }
  };
  {
    bp::Pipeline pass1(in.crane, in.imu, std::nullopt, std::nullopt, params);
    pass1.on_unit_sample = [&](int unit, double t_s, const Eigen::Vector3d&, const Eigen::Vector3d& gyro) {
      if (unit < 2 || unit > 5) return;
      Window& w = windows[static_cast<size_t>(unit)];
      const double dt = t_s - w.last_s;
      if (!w.open || dt <= 0 || dt > 0.05) {  // start, or a gap: begin a new window
        w = {true, t_s, t_s, Eigen::Vector3d::Zero()};
        return;
      }
      w.integral += gyro * dt;
      w.last_s = t_s;
      if (w.last_s - w.start_s >= kWindow_s) {
        close_window(unit, w);
        w = {true, t_s, t_s, Eigen::Vector3d::Zero()};
      }
    };
    bt::run_recording(pass1, a.recording, &ref);
  }
  pose::PoseCalibration gyro_cal;
  gyro_cal.angles_fitted = false;
  {
    size_t best_lag = 0;
    double best = std::numeric_limits<double>::infinity();
    for (size_t l = 0; l < lags_s.size(); ++l) {
      double sum = 0;
      for (int k = 2; k <= 5; ++k) {
        std::string why;
        if (const auto g = fits[l][static_cast<size_t>(k)]->fit({}, why)) sum += g->residual_radps * g->residual_radps;
      }
      if (sum > 0 && sum < best) {
        best = sum;
        best_lag = l;
      }
    }
    std::printf("calib pose: ECU latency %.0f ms (the gyros fit it best)\n", lags_s[best_lag] * 1e3);
    for (int k = 2; k <= 5; ++k) {
      std::string why;
      const auto g = fits[best_lag][static_cast<size_t>(k)]->fit({}, why);
      if (!g) {
        std::fprintf(stderr, "calib pose: warning: unit %d: gyro not fitted (%s); its gyro is used as calibrated and its axis as Table 2 says\n", k, why.c_str());
        continue;
      }
      const pose::PlaneAxes nominal = pose::plane_axes(bt::kinematics_of(in), k);
      std::printf("calib pose: unit %d gyro: gain %.4f about its joint, %.4f about the slew; joint axis %.2f deg from Table 2's; fit %.3f deg/s rms\n",
                  k, g->joint_axis ? g->joint_gain : 1.0, g->slew_travel_rad > 0 ? g->slew_gain : 1.0,
                  g->joint_axis ? std::acos(std::min(1.0, std::abs(g->joint_axis->dot(nominal.axis)))) / kDeg : 0.0,
                  g->residual_radps / kDeg);
      gyro_cal.gyro[static_cast<size_t>(k)] = g;
    }
  }
  // Pass 2: the gammas with the gyros corrected and the measured joint axes;
  // the reference pose drives the motion compensation meanwhile.
  bp::Pipeline pipe(in.crane, in.imu, gyro_cal, std::nullopt, params);
  std::vector<pose::PoseSample> samples;
  uint64_t outside_reference = 0;
  pipe.on_angles = [&](const bp::AngleOutput& o) {
    const auto t_us = static_cast<int64_t>(std::llround(o.t_s * 1e6));
    const auto r = ref.at(t_us);
    if (!r) {
      ++outside_reference;
      return;
    }
    pose::PoseSample s;
    s.t_s = o.t_s;
    s.gamma_rad = o.gamma_rad;
    for (int k = 2; k <= 5; ++k) s.valid[static_cast<size_t>(k)] = pipe.unit(k).frames > 0;
    s.q2_ref_rad = r->q2_rad;
    s.q3_ref_rad = r->q3_rad;
    // Still: the ECU says no joint moved over the last settle_s and the next
    // 0.5 s (the boom's ringing and the filters' low-pass have settled by
    // then). The IMUs' own rest test is not asked: on a real crane the
    // ringing and the tool's sway keep it from ever passing.
    s.still = true;
    double lo[4] = {1e9, 1e9, 1e9, 1e9}, hi[4] = {-1e9, -1e9, -1e9, -1e9};
    for (double dt = -a.settle_s; dt <= 0.5 + 1e-9 && s.still; dt += 0.1) {
      const auto q = ref.at(t_us + static_cast<int64_t>(std::llround(dt * 1e6)));
      if (!q) {
        s.still = false;
        break;
      }
      const double v[4] = {q->q1_rad, q->q2_rad, q->q3_rad, q->q4_m};
      for (int k = 0; k < 4; ++k) {
        lo[k] = std::min(lo[k], v[k]);
        hi[k] = std::max(hi[k], v[k]);
      }
    }
    const double limit = a.still_travel_deg * kDeg;
    s.still = s.still && hi[0] - lo[0] < limit && hi[1] - lo[1] < limit && hi[2] - lo[2] < limit && hi[3] - lo[3] < 0.005;
    samples.push_back(s);
  };
  bt::run_recording(pipe, a.recording, &ref);
  bt::require_angle_units(pipe, in, a.recording);
  if (samples.empty())
    throw std::runtime_error(a.recording + ": no sample overlaps the CAN reference in time (" + a.can + ")");

  const pose::PoseFitMethod method =
      a.method == "design-document" ? pose::PoseFitMethod::kDesignDocument : pose::PoseFitMethod::kRobust;
  pose::PoseCalibration cal;
  const size_t still = static_cast<size_t>(std::count_if(samples.begin(), samples.end(), [](const pose::PoseSample& s) { return s.still; }));
  pose::PoseFitMethod used = method;
  if (method == pose::PoseFitMethod::kRobust && still < kMinStillSamples) {
    // Too few rests in the drive for the robust fit: say so, and use the
    // design document's means over the whole drive instead.
    std::fprintf(stderr,
                 "calib pose: warning: %s: only %zu still samples (%zu needed for the robust fit; pause 3-5 s "
                 "between motions); using the design document's means over all %zu samples\n",
                 a.recording.c_str(), still, kMinStillSamples, samples.size());
    used = pose::PoseFitMethod::kDesignDocument;
  }
  try {
    cal = pose::fit_pose_calibration(samples, used);
    cal.gyro = gyro_cal.gyro;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(a.recording + " + " + a.can + ": " + e.what());
  }
  // In-sample check of what was fitted: the error over the drive, with and
  // without unit 2. Unit 2 rides the telescope: its acceleration along the
  // boom and its arm in a slew depend on the extension, which nothing
  // compensates when the extension is unknown; it joins q3 only where it
  // makes the whole drive better.
  const auto drive_errors = [&](const pose::PoseCalibration& c, std::vector<double>& e2, std::vector<double>& e3) {
    e2.clear();
    e3.clear();
    for (const auto& s : samples) {
      const pose::JointAngles q = pose::estimate_joint_angles(c, s.gamma_rad[3], s.gamma_rad[4], s.gamma_rad[5],
                                                              s.valid[2] ? std::optional<double>(s.gamma_rad[2]) : std::nullopt);
      e2.push_back(pose::wrap_angle(q.q2_rad - s.q2_ref_rad) / kDeg);
      e3.push_back(pose::wrap_angle(q.q3_rad - s.q3_ref_rad) / kDeg);
    }
  };
  std::vector<double> e2, e3;
  if (cal.beta3_unit2_rad) {
    pose::PoseCalibration without = cal;
    without.beta3_unit2_rad.reset();
    std::vector<double> e2w, e3w;
    drive_errors(without, e2w, e3w);
    drive_errors(cal, e2, e3);
    const double with_rmse = boomsense::timing::compute_error_stats(e3).rmse;
    const double without_rmse = boomsense::timing::compute_error_stats(e3w).rmse;
    if (with_rmse > 0.95 * without_rmse) {
      std::printf("calib pose: unit 2 left out of q3 (drive q3 rmse %.3f deg with it, %.3f without)\n", with_rmse,
                  without_rmse);
      cal.beta3_unit2_rad.reset();
    } else {
      std::printf("calib pose: unit 2 joins unit 3 for q3 (drive q3 rmse %.3f deg with it, %.3f without)\n", with_rmse,
                  without_rmse);
    }
  }
  drive_errors(cal, e2, e3);
  const auto s2 = boomsense::timing::compute_error_stats(e2), s3 = boomsense::timing::compute_error_stats(e3);
  std::filesystem::create_directories(a.calib);
  const auto path = bp::pose_calibration_path(a.calib);
  bp::write_pose_calibration(cal, path);
  std::printf("calib pose: %s: beta2 %.4f deg, beta3 %.4f deg%s, from %zu of %zu samples (%s)\n", path.c_str(),
              cal.beta2_rad / kDeg, cal.beta3_rad / kDeg,
              cal.beta3_unit2_rad ? (", beta3(unit 2) " + std::to_string(*cal.beta3_unit2_rad / kDeg) + " deg").c_str() : "",
              cal.samples_used, samples.size(), used == pose::PoseFitMethod::kRobust ? "robust" : "design-document");
  std::printf("calib pose: in-sample error q2 rmse %.3f max %.3f deg, q3 rmse %.3f max %.3f deg\n", s2.rmse, s2.max_abs,
              s3.rmse, s3.max_abs);
  if (outside_reference > 0)
    std::fprintf(stderr, "calib pose: warning: %llu output times outside the CAN reference were not used\n",
                 static_cast<unsigned long long>(outside_reference));
}

void add_calib_pose_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* cmd = bt::subcommand_group(app, "calib", "Calibrations: imu, pose, impacts")
                  ->add_subcommand("pose", "Fit the joint-angle calibration from a motion drive and the ECU reference");
  cmd->add_option("--config", args->config, "Crane TOML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calib", args->calib, "Calibration directory (IMU calibrations in, pose.json out)")->required();
  cmd->add_option("--can", args->can, "ECU reference, candump -l log")->required()->check(CLI::ExistingFile);
  cmd->add_option("--method", args->method, "robust (still samples, medians; default) or design-document (eqs. 5-6 means)")
      ->check(CLI::IsMember({"robust", "design-document"}));
  cmd->add_flag("--no-slew-compensation", args->no_slew_compensation,
                "Do not subtract the slew's centripetal acceleration (the design document's behaviour)");
  cmd->add_option("--attitude", args->attitude, "Attitude filter: improved (default; 1 s low-pass for cranes), broad (improved with the 3 s low-pass tuned on BROAD) or paper (Hyyti and Visala 2015 as published)")
      ->check(CLI::IsMember({"improved", "broad", "paper"}));
  cmd->add_option("recording", args->recording, "REC.tsv of the calibration drive")->required()->check(CLI::ExistingFile);
  cmd->callback([args] { run(*args); });
}

BOOMSENSE_REGISTER_COMMAND("calib pose", add_calib_pose_command);

}  // namespace
