// `boomsense calib pose --config CRANE.toml --calib DIR --can CAN.log REC.tsv`
// (INTERFACES section 5): the joint-angle calibration (design document
// section 4.3.2, eqs. 5 and 6) from a motion recording and the ECU reference
// (offline::fit_pose_drive); this file parses the arguments and prints.
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "boomsense/can/reference.hpp"
#include "boomsense/offline/pose_drive.hpp"
#include "command_registry.hpp"
#include "offline.hpp"

namespace {

namespace bo = boomsense::offline;
namespace pose = boomsense::pose;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Args {
  bool no_slew_compensation = false;
  std::string attitude = "improved";
  std::string config, calib, can, recording, method = "robust";
  double still_rate_degps = 0.2;
};

void run(const Args& a) {
  const auto in = boomsense::pipeline::load_pipeline_inputs(a.config, a.calib);
  const boomsense::can::ReferenceLog ref = boomsense::can::load_reference_log(a.can, boomsense::can::load_reference_layout(a.config));
  bo::PoseDriveParams params;
  params.method = a.method == "design-document" ? pose::PoseFitMethod::kDesignDocument : pose::PoseFitMethod::kRobust;
  params.still_rate_degps = a.still_rate_degps;
  const bo::PoseDriveReport rep = bo::fit_pose_drive(
      in, a.recording, ref.series, a.can, params,
      bo::offline_pipeline_params(boomsense::tool::attitude_variant(a.attitude), !a.no_slew_compensation),
      [](const std::string& w) { std::fprintf(stderr, "calib pose: warning: %s\n", w.c_str()); },
      boomsense::tool::progress_line(a.recording));
  const pose::PoseCalibration& cal = rep.fit.calibration;
  std::filesystem::create_directories(a.calib);
  const auto path = boomsense::pipeline::pose_calibration_path(a.calib);
  boomsense::pipeline::write_pose_calibration(cal, path);
  std::printf("calib pose: %s: beta2 %.4f deg, beta3 %.4f deg%s, from %zu of %zu samples (%s)\n", path.c_str(),
              cal.beta2_rad / kDeg, cal.beta3_rad / kDeg,
              cal.beta3_unit2_rad ? (", beta3(unit 2) " + std::to_string(*cal.beta3_unit2_rad / kDeg) + " deg").c_str() : "",
              cal.samples_used, rep.fit.samples,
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
  cmd->add_option("--method", args->method, "robust (still samples, medians; default) or design-document (eqs. 5-6 means)")
      ->check(CLI::IsMember({"robust", "design-document"}));
  cmd->add_flag("--no-slew-compensation", args->no_slew_compensation,
                "Do not subtract the slew's centripetal acceleration (the design document's behaviour)");
  boomsense::tool::add_attitude_option(*cmd, args->attitude);
  cmd->add_option("recording", args->recording, "REC.tsv of the calibration drive")->required()->check(CLI::ExistingFile);
  cmd->callback([args] { run(*args); });
}

BOOMSENSE_REGISTER_COMMAND("calib pose", add_calib_pose_command);

}  // namespace
