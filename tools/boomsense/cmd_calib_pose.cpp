// `boomsense calib pose --config CRANE.toml --calib DIR (--can CAN.log | --levels LEVELS.csv) REC.tsv`
// (both: the ECU the reference, the level's readings kept for replay --levels)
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

struct CalibPoseArgs {
  bool no_slew_compensation = false, no_gyro_fit = false, all_terms = false, no_gravity_gyro = false;
  std::string attitude = "improved", pipeline = "ours";
  std::string config, calib, can, levels, recording, method = "robust", terms = "auto";
  double still_travel_deg = 0.1, settle_s = 1.5;
};

// The held-out choice (issue 22): the accelerometers, the table of the
// model's candidates, the gyros' decision.
void print_heldout(const bo::HeldOutReport& ho) {
  std::printf("calib pose: the drive: %zu rests, %zu steady slews, %zu held-out parts (a rest and the motion after it)\n",
              ho.rests, ho.slew_phases, ho.parts);
  if (ho.levels) {
    std::printf("calib pose: no ECU: %zu level readings used (%zu dropped)\n", ho.level_readings, ho.level_dropped.size());
    std::printf("calib pose: %s\n", ho.column.c_str());
    std::printf("calib pose: %s\n", ho.level_reference.c_str());
  }
  for (const auto& u : ho.accel) {
    std::printf("calib pose: unit %d accelerometer (%zu poses, %zu rests):", u.unit, u.poses, u.rests);
    for (const auto& s : u.accel.scores)
      std::printf(" %s %.3f deg / %.4f m/s^2;", pose::to_string(s.terms), s.rest_angle_rms_deg, s.pose_norm_rms_mps2);
    std::printf(" -> %s\n", u.accel.why.c_str());
    const auto& c = u.accel.cross_rad;
    const auto& s = u.accel.cross_sigma_rad;
    if (s.minCoeff() < 0.0)
      std::printf("calib pose: unit %d non-orthogonality not fitted (calib imu's joint model, and not refined here)\n",
                  u.unit);
    else
      std::printf("calib pose: unit %d non-orthogonality cxy %+.1f +- %.1f, cxz %+.1f +- %.1f, cyz %+.1f +- %.1f mrad%s\n",
                  u.unit, c.x() * 1e3, s.x() * 1e3, c.y() * 1e3, s.y() * 1e3, c.z() * 1e3, s.z() * 1e3,
                  u.accel.terms == pose::AccelTerms::kNone ? " (calib imu's)" : " (refined)");
  }
  const auto table = [](const char* title, const pose::ModelSelection& sel) {
    std::printf("calib pose: held out, %s: candidate -> lift RMSE, transfer RMSE, max in slews, extrapolated parts "
                "RMSE (deg)\n",
                title);
    for (const auto& t : sel.tried)
      std::printf("calib pose:   %-60s %.3f  %.3f  %.3f  %.3f (%zu of %zu parts)\n", t.terms.describe().c_str(),
                  t.lift_rmse_deg, t.transfer_rmse_deg, t.slew_max_deg, t.extrapolation_rmse_deg,
                  t.extrapolation_parts, t.parts);
  };
  for (const auto& l : ho.gyro_refinement) std::printf("calib pose: %s\n", l.c_str());
  table("gyros corrected", ho.with_gyros);
  table("gyros as calibrated", ho.without_gyros);
  std::printf("calib pose: %s\n", ho.gyro_decision.c_str());
  const auto& sel = ho.gyros_used ? ho.with_gyros : ho.without_gyros;
  for (const auto& st : sel.steps) std::printf("calib pose: %s\n", st.c_str());
  std::printf("calib pose: kept: %s\n", sel.chosen.describe().c_str());
}

void run_calib_pose(const CalibPoseArgs& a) {
  // pose.json and impacts.json are not loaded: this replaces the one, and a
  // stale or broken one must never block a new fit.
  const auto in = boomsense::calibration_files::load_pipeline_inputs(a.config, a.calib, {false, false});
  // Every input, refused as the output before the fit runs (and again when written).
  const auto path = boomsense::calibration_files::pose_calibration_path(a.calib);
  std::vector<std::filesystem::path> inputs = in.files;
  inputs.push_back(a.recording);
  if (!a.can.empty()) inputs.push_back(a.can);
  if (!a.levels.empty()) inputs.push_back(a.levels);
  boomsense::protocol::refuse_input_as_output(path, inputs);
  const bo::PipelineChoice choice = boomsense::tool::pipeline_choice(a.pipeline);
  if (!a.levels.empty() && (choice == bo::PipelineChoice::kDesignDocument || a.method == "design-document" || a.all_terms))
    throw CLI::ValidationError("--levels", "works with our pipeline only (the design document calibrates against an ECU)");
  bo::PoseDriveParams params;
  params.method = a.method == "design-document" || choice == bo::PipelineChoice::kDesignDocument
                      ? pose::PoseFitMethod::kDesignDocument
                      : pose::PoseFitMethod::kRobust;
  params.still_travel_deg = a.still_travel_deg;
  params.settle_s = a.settle_s;
  params.fit_gyros = !a.no_gyro_fit && choice == bo::PipelineChoice::kOurs;
  params.heldout = !a.all_terms;
  // With a level the gyros' only fit is the refinement by gravity, so
  // --no-gyro-fit leaves that out too (the gyros as calibrated, Table 2's axes).
  params.gyro_by_gravity = !a.no_gravity_gyro && !(a.no_gyro_fit && !a.levels.empty());
  if (a.terms != "auto") {
    pose::PoseModelTerms t;
    std::string rest = a.terms;
    while (!rest.empty()) {
      const auto comma = rest.find(',');
      const std::string name = rest.substr(0, comma);
      rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
      if (name == "lever_arms") t.lever_arms = true;
      else if (name == "bend_inner") t.bend_inner = true;
      else if (name == "bend_outer") t.bend_outer = true;
      else if (name == "unit2") t.unit2 = true;
      else if (name != "offsets") throw CLI::ValidationError("--terms", "unknown term '" + name + "' (offsets, lever_arms, bend_inner, bend_outer, unit2)");
    }
    params.forced_terms = t;
  }
  const auto warn = [](const std::string& w) { std::fprintf(stderr, "calib pose: warning: %s\n", w.c_str()); };
  const auto pipeline_params =
      bo::offline_pipeline_params(boomsense::tool::attitude_variant(a.attitude), !a.no_slew_compensation, choice);
  bo::PoseDriveReport rep;
  // The readings are parsed before the fit, so a bad file stops it at once.
  const std::vector<bo::LevelReading> readings =
      a.levels.empty() ? std::vector<bo::LevelReading>{} : bo::read_levels_csv(a.levels);
  std::string level_note;
  if (!a.levels.empty() && a.can.empty()) {
    rep = bo::fit_pose_levels(in, a.recording, readings, a.levels, params, pipeline_params, warn,
                              boomsense::tool::progress_line(a.recording));
  } else {
    const boomsense::can::ReferenceLog ref =
        boomsense::tool::load_reference(a.can, boomsense::can::load_reference_layout(a.config), "calib pose");
    rep = bo::fit_pose_drive(in, a.recording, ref.series, a.can, params, pipeline_params, warn,
                             boomsense::tool::progress_line(a.recording));
    // With --levels too: the level's readings kept beside the ECU calibration.
    if (!a.levels.empty())
      level_note =
          bo::keep_level_reference(rep.fit.calibration, in, a.recording, readings, a.levels, pipeline_params, warn);
  }
  const pose::PoseCalibration& cal = rep.fit.calibration;
  std::filesystem::create_directories(a.calib);
  boomsense::calibration_files::write_pose_calibration(cal, path, inputs);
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
      if (g->slew_free_axis_deg)
        std::printf(" (%.2f deg from the axis of the %zu windows without slew)", *g->slew_free_axis_deg,
                    g->slew_free_windows);
      std::printf("; %.3f deg/s rms left\n", g->residual_radps / kDeg);
    }
  }
  const bo::HeldOutReport& ho = rep.heldout;
  if (ho.ran) {
    print_heldout(ho);
  } else if (!std::isnan(rep.fit.q3_rmse_with_unit2_deg)) {
    std::printf("calib pose: unit 2 %s q3 (the drive's q3 rmse %.3f deg with it, %.3f without)\n",
                rep.fit.unit2_used ? "joins unit 3 for" : "left out of", rep.fit.q3_rmse_with_unit2_deg,
                rep.fit.q3_rmse_without_unit2_deg);
  }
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
  for (const auto& l : ho.lacks) std::fprintf(stderr, "calib pose: warning: the drive lacks: %s\n", l.c_str());
  if (!level_note.empty()) std::printf("calib pose: %s\n", level_note.c_str());
  if (cal.envelope.known)
    std::printf("calib pose: calibrated envelope: lift %.1f..%.1f deg, transfer %.1f..%.1f deg, steady slews up to %.0f "
                "deg/s (estimates beyond are flagged as extrapolated)\n",
                cal.envelope.q2_min_rad / kDeg, cal.envelope.q2_max_rad / kDeg, cal.envelope.q3_min_rad / kDeg,
                cal.envelope.q3_max_rad / kDeg, cal.envelope.slew_rate_max_radps / kDeg);
}

void add_calib_pose_command(CLI::App& app) {
  auto args = std::make_shared<CalibPoseArgs>();
  auto* cmd = boomsense::tool::subcommand_group(app, "calib", "Calibrations: imu, pose, impacts")
                  ->add_subcommand("pose", "Fit the joint-angle calibration from a motion drive and the ECU reference (--can) or a digital level's readings (--levels)");
  cmd->add_option("--config", args->config, "Crane TOML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calib", args->calib, "Calibration directory (IMU calibrations in, pose.json out)")->required();
  cmd->add_option("--can", args->can, "ECU reference, candump -l log")->check(CLI::ExistingFile);
  cmd->add_option("--levels", args->levels,
                  "No ECU: a digital level's readings at the drive's rests, LEVELS.csv "
                  "(time_s,segment,inclination_deg; INTERFACES section 5, docs/pose.md); with --can the ECU is the "
                  "reference and the readings are kept for later sessions' checks (replay --levels)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--method", args->method,
                  "robust (per-rest medians over the ECU's rests; default) or design-document (eqs. 5-6 means)")
      ->check(CLI::IsMember({"robust", "design-document"}));
  cmd->add_option("--still-travel", args->still_travel_deg,
                  "A joint moving less than this (deg) over the window is still")
      ->check(boomsense::cli::in_range(0.001, 5.0));
  cmd->add_option("--settle", args->settle_s, "Still this long (s) before a sample counts (the ringing settles)")
      ->check(boomsense::cli::in_range(0.0, 10.0));
  cmd->add_flag("--no-gyro-fit", args->no_gyro_fit,
                "Keep the gyros as calibrated and the joint axes as Table 2 says (with --levels: no refinement by "
                "gravity either)");
  cmd->add_option("--terms", args->terms,
                  "auto (default: chosen held out) or the model's terms as a comma list: offsets, lever_arms, bend_inner, "
                  "bend_outer, unit2")
      ->capture_default_str();
  cmd->add_flag("--no-gravity-gyro", args->no_gravity_gyro,
                "Keep the gyros' axes as the ECU fit measured them (no refinement by gravity between rests)");
  cmd->add_flag("--all-terms", args->all_terms,
                "Issue 12's fit: every term without the held-out choice (no accelerometer refinement, no model terms)");
  cmd->add_flag(
      "--no-slew-compensation", args->no_slew_compensation,
      "Do not subtract the joints' rigid-body acceleration (slew, lift, transfer; the design document's behaviour)");
  boomsense::tool::add_attitude_option(*cmd, args->attitude);
  boomsense::tool::add_pipeline_option(*cmd, args->pipeline);
  cmd->add_option("recording", args->recording, "REC.tsv of the calibration drive")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->callback([args] {
    if (args->can.empty() && args->levels.empty())
      throw CLI::RequiredError("--can or --levels (the ECU's log, or a digital level's readings)");
    run_calib_pose(*args);
  });
}

BOOMSENSE_REGISTER_COMMAND("calib pose", add_calib_pose_command);

}  // namespace
