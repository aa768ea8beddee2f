// `boomsense calib pose --config CRANE.toml --calib DIR --can CAN.log REC.tsv`
// (INTERFACES section 5): the joint-angle calibration (design document
// section 4.3.2, eqs. 5 and 6) from a motion recording and the ECU reference.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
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
  double still_rate_degps = 0.2;
};

void run(const Args& a) {
  const bt::OfflineInputs in = bt::load_offline_inputs(a.config, a.calib);
  const boomsense::can::ReferenceLog ref = bt::load_reference_or_throw(a.can);
  bp::PipelineParams params;
  params.compensate_slew = !a.no_slew_compensation;
  if (a.attitude == "paper") params.attitude = boomsense::attitude::paper_params();
  if (a.attitude == "broad") params.attitude = boomsense::attitude::improved_params();
  params.detect_impacts = false;
  // No pose calibration yet: the pipeline gives gammas; the reference pose
  // drives the slew compensation meanwhile.
  bp::Pipeline pipe(in.crane, in.imu, std::nullopt, std::nullopt, params);
  std::vector<pose::PoseSample> samples;
  uint64_t outside_reference = 0;
  pipe.on_angles = [&](const bp::AngleOutput& o) {
    const auto r = ref.series.at(o.t_s);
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
    // Still: the attitude filters of units 3-5 at rest and the reference
    // joints not moving over +-0.5 s.
    const auto before = ref.series.at(o.t_s - 0.5), after = ref.series.at(o.t_s + 0.5);
    const double limit = a.still_rate_degps * kDeg;  // rad per second over the 1 s span
    s.still = o.still && before && after && std::abs(after->q1_rad - before->q1_rad) < limit &&
              std::abs(after->q2_rad - before->q2_rad) < limit && std::abs(after->q3_rad - before->q3_rad) < limit;
    samples.push_back(s);
  };
  bt::run_recording(pipe, a.recording, &ref.series);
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
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(a.recording + " + " + a.can + ": " + e.what());
  }
  // In-sample check of what was fitted: the error over the drive.
  std::vector<double> e2, e3;
  for (const auto& s : samples) {
    const pose::JointAngles q = pose::estimate_joint_angles(cal, s.gamma_rad[3], s.gamma_rad[4], s.gamma_rad[5],
                                                            s.valid[2] ? std::optional<double>(s.gamma_rad[2]) : std::nullopt);
    e2.push_back(pose::wrap_angle(q.q2_rad - s.q2_ref_rad) / kDeg);
    e3.push_back(pose::wrap_angle(q.q3_rad - s.q3_ref_rad) / kDeg);
  }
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
