// `boomsense calib pose --config CRANE.toml --calib DIR --can CAN.log REC.tsv`
// (INTERFACES section 5): the joint-angle calibration (design document
// section 4.3.2, eqs. 5 and 6, and ours: each unit's gyro against the ECU;
// docs/pose.md) from a motion recording and the ECU reference
// (offline::fit_pose_drive); this file parses the arguments and prints.
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "boomsense/can/reference.hpp"
#include "boomsense/cli/numeric.hpp"
#include "boomsense/offline/pose_drive.hpp"
#include "boomsense/protocol/files.hpp"
#include "command_registry.hpp"
#include "offline.hpp"

namespace {

namespace bo = boomsense::offline;
namespace pose = boomsense::pose;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Args {
  bool no_slew_compensation = false, no_gyro_fit = false;
  std::string attitude = "improved", pipeline = "ours";
  std::string config, calib, can, recording, method = "robust";
  double still_travel_deg = 0.1, settle_s = 1.5;
};

void run(const Args& a) {
  // pose.json and impacts.json are not loaded: this replaces the one, and a
  // stale or broken one must never block a new fit.
  const auto in = boomsense::pipeline::load_pipeline_inputs(a.config, a.calib, {false, false});
  // Every input, refused as the output before the fit runs (and again when written).
  const auto path = boomsense::pipeline::pose_calibration_path(a.calib);
  std::vector<std::filesystem::path> inputs = in.files;
  inputs.insert(inputs.end(), {a.recording, a.can});
  boomsense::protocol::refuse_input_as_output(path, inputs);
  const boomsense::can::ReferenceLog ref =
      boomsense::tool::load_reference(a.can, boomsense::can::load_reference_layout(a.config), "calib pose");
  const bo::PipelineChoice choice = boomsense::tool::pipeline_choice(a.pipeline);
  bo::PoseDriveParams params;
  params.method = a.method == "design-document" || choice == bo::PipelineChoice::kDesignDocument
                      ? pose::PoseFitMethod::kDesignDocument
                      : pose::PoseFitMethod::kRobust;
  params.still_travel_deg = a.still_travel_deg;
  params.settle_s = a.settle_s;
  params.fit_gyros = !a.no_gyro_fit && choice == bo::PipelineChoice::kOurs;
  const bo::PoseDriveReport rep = bo::fit_pose_drive(
      in, a.recording, ref.series, a.can, params,
      bo::offline_pipeline_params(boomsense::tool::attitude_variant(a.attitude), !a.no_slew_compensation, choice),
      [](const std::string& w) { std::fprintf(stderr, "calib pose: warning: %s\n", w.c_str()); },
      boomsense::tool::progress_line(a.recording));
  const pose::PoseCalibration& cal = rep.fit.calibration;
  std::filesystem::create_directories(a.calib);
  boomsense::pipeline::write_pose_calibration(cal, path, inputs);
  if (rep.gyros_fitted) {
    std::printf("calib pose: ECU latency %.0f ms (the one the gyros fit best)\n", rep.gyros.latency_s * 1e3);
    const boomsense::crane::Kinematics kinematics(in.crane.geometry);
    for (int k = 2; k <= 5; ++k) {
      const auto& g = rep.gyros.units[static_cast<size_t>(k)].fit;
      if (!g) continue;
      std::printf("calib pose: unit %d gyro: gain %s about its joint, %s about the slew", k,
                  g->joint_axis ? std::to_string(g->joint_gain).substr(0, 6).c_str() : "-",
                  g->slew_travel_rad > 0 ? std::to_string(g->slew_gain).substr(0, 6).c_str() : "-");
      if (g->joint_axis)
        std::printf(
            "; joint axis %.2f deg from Table 2's",
            std::acos(std::min(1.0, std::abs(g->joint_axis->dot(pose::plane_axes(kinematics, k).axis)))) / kDeg);
      std::printf("; %.3f deg/s rms left\n", g->residual_radps / kDeg);
    }
  }
  if (!std::isnan(rep.fit.q3_rmse_with_unit2_deg))
    std::printf("calib pose: unit 2 %s q3 (the drive's q3 rmse %.3f deg with it, %.3f without)\n",
                rep.fit.unit2_used ? "joins unit 3 for" : "left out of", rep.fit.q3_rmse_with_unit2_deg,
                rep.fit.q3_rmse_without_unit2_deg);
  std::printf(
      "calib pose: %s: beta2 %.4f deg, beta3 %.4f deg%s, from %zu of %zu samples in %zu rests (%s)\n", path.c_str(),
      cal.beta2_rad / kDeg, cal.beta3_rad / kDeg,
      cal.beta3_unit2_rad ? (", beta3(unit 2) " + std::to_string(*cal.beta3_unit2_rad / kDeg) + " deg").c_str() : "",
      cal.samples_used, rep.fit.samples, cal.rests,
      rep.fit.used == pose::PoseFitMethod::kRobust ? "robust" : "design-document");
  std::printf("calib pose: in-sample error q2 rmse %.3f max %.3f deg, q3 rmse %.3f max %.3f deg\n",
              rep.fit.q2_error_deg.rmse, rep.fit.q2_error_deg.max_abs, rep.fit.q3_error_deg.rmse,
              rep.fit.q3_error_deg.max_abs);
  if (rep.outside_reference > 0)
    std::fprintf(stderr, "calib pose: warning: %llu output times outside the CAN reference were not used\n",
                 static_cast<unsigned long long>(rep.outside_reference));
}

void add_calib_pose_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* cmd = boomsense::tool::subcommand_group(app, "calib", "Calibrations: imu, pose, impacts")
                  ->add_subcommand("pose", "Fit the joint-angle calibration from a motion drive and the ECU reference");
  cmd->add_option("--config", args->config, "Crane TOML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calib", args->calib, "Calibration directory (IMU calibrations in, pose.json out)")->required();
  cmd->add_option("--can", args->can, "ECU reference, candump -l log")->required()->check(CLI::ExistingFile);
  cmd->add_option("--method", args->method,
                  "robust (per-rest medians over the ECU's rests; default) or design-document (eqs. 5-6 means)")
      ->check(CLI::IsMember({"robust", "design-document"}));
  cmd->add_option("--still-travel", args->still_travel_deg,
                  "A joint moving less than this (deg) over the window is still")
      ->check(boomsense::cli::in_range(0.001, 5.0));
  cmd->add_option("--settle", args->settle_s, "Still this long (s) before a sample counts (the ringing settles)")
      ->check(boomsense::cli::in_range(0.0, 10.0));
  cmd->add_flag("--no-gyro-fit", args->no_gyro_fit, "Keep the gyros as calibrated and the joint axes as Table 2 says");
  cmd->add_flag(
      "--no-slew-compensation", args->no_slew_compensation,
      "Do not subtract the joints' rigid-body acceleration (slew, lift, transfer; the design document's behaviour)");
  boomsense::tool::add_attitude_option(*cmd, args->attitude);
  boomsense::tool::add_pipeline_option(*cmd, args->pipeline);
  cmd->add_option("recording", args->recording, "REC.tsv of the calibration drive")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->callback([args] { run(*args); });
}

BOOMSENSE_REGISTER_COMMAND("calib pose", add_calib_pose_command);

}  // namespace
