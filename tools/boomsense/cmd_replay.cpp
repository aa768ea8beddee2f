// `boomsense replay --config CRANE.toml --calib DIR [--angles A.csv]
//  [--impacts E.csv] [--can CAN.log] [--levels LEVELS.csv] REC.tsv` (INTERFACES
// section 5; --levels is ours, docs/pose.md): the
// recording through the same pipeline the live client runs
// (offline::run_replay); this file parses the arguments and prints.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "boomsense/can/reference.hpp"
#include "boomsense/offline/replay.hpp"
#include "boomsense/protocol/files.hpp"
#include "boomsense/timing/error_stats.hpp"
#include "command_registry.hpp"
#include "offline.hpp"

namespace {

namespace bo = boomsense::offline;

struct ReplayArgs {
  bool no_slew_compensation = false;
  bool angle_quality = false;
  std::string attitude = "improved", pipeline = "ours";
  std::string config, calib, angles, impacts, can, levels, recording;
};

void run_replay(const ReplayArgs& a) {
  // Two outputs that are one file are refused before anything is read or written.
  boomsense::protocol::refuse_shared_outputs({{"--angles", a.angles}, {"--impacts", a.impacts}});
  const auto in = boomsense::calibration_files::load_pipeline_inputs(a.config, a.calib);
  std::optional<boomsense::can::ReferenceLog> ref;
  if (!a.can.empty())
    ref = boomsense::tool::load_reference(a.can, boomsense::can::load_reference_layout(a.config), "replay");
  bo::ReplayJob job;
  job.recording = a.recording;
  job.angles_csv = a.angles;
  job.angle_quality = a.angle_quality;
  job.impacts_csv = a.impacts;
  job.reference = ref ? &ref->series : nullptr;
  std::vector<bo::LevelReading> levels;
  if (!a.levels.empty()) {
    levels = bo::read_levels_csv(a.levels);
    job.levels = &levels;
    job.levels_name = a.levels;
  }
  // Every input, calibration files included: an output naming one is
  // refused before anything is written.
  job.inputs = in.files;
  job.inputs.emplace_back(a.recording);
  if (!a.can.empty()) job.inputs.emplace_back(a.can);
  if (!a.levels.empty()) job.inputs.emplace_back(a.levels);
  job.params = bo::offline_pipeline_params(boomsense::tool::attitude_variant(a.attitude), !a.no_slew_compensation,
                                           boomsense::tool::pipeline_choice(a.pipeline));
  const bo::ReplayResult r = bo::run_replay(in, a.calib, job, boomsense::tool::progress_line(a.recording));

  if (r.rezero) {
    for (const auto& why : r.rezero->dropped) std::fprintf(stderr, "replay: warning: %s\n", why.c_str());
    constexpr double kDegPerRad = 57.29577951308232;
    const double d2 = r.rezero->beta2_change_rad * kDegPerRad, d3 = r.rezero->beta3_change_rad * kDegPerRad;
    std::printf(
        "replay: re-zeroed from %s (%zu segment-2 and %zu segment-3 readings): lift %+.3f deg, lift + transfer "
        "%+.3f deg against the calibration\n",
        a.levels.c_str(), r.rezero->used[0], r.rezero->used[1], d2, d3);
    // A session's bias moves the angles by about 0.1 deg (docs/pose.md);
    // much more is a misread level or a level on the wrong segment.
    if (std::abs(d2) > 0.5 || std::abs(d3) > 0.5)
      std::fprintf(stderr,
                   "replay: warning: %s: a re-zero of more than 0.5 deg (lift %+.3f, lift + transfer %+.3f): check the "
                   "readings (segment, sign, the level's zero) or recalibrate (docs/pose.md)\n",
                   a.levels.c_str(), d2, d3);
  }
  const auto& st = r.stats;
  boomsense::tool::warn_dropped(st, a.recording, "replay");
  std::printf("replay: %llu frames, %llu unknown serial, %llu duplicates, %llu out of order\n",
              static_cast<unsigned long long>(r.run.rows), static_cast<unsigned long long>(st.unknown_serial),
              static_cast<unsigned long long>(st.duplicates), static_cast<unsigned long long>(st.out_of_order));
  std::printf("replay: %llu joint-angle rows, %llu impacts (%llu events rejected as non-impacts)\n",
              static_cast<unsigned long long>(r.angle_rows), static_cast<unsigned long long>(r.impact_rows),
              static_cast<unsigned long long>(st.rejected_impacts));
  if (r.q2_extrapolated + r.q3_extrapolated > 0 && in.pose && in.pose->envelope.known) {
    // The estimates beyond what the calibration drive showed (issue 22).
    const auto& e = in.pose->envelope;
    std::fprintf(stderr,
                 "replay: warning: %s: %.1f %% of the lift and %.1f %% of the transfer estimates lie outside the "
                 "calibrated envelope (drove lift %.0f..%.0f, transfer %.0f..%.0f deg; calibrated %.0f..%.0f and "
                 "%.0f..%.0f deg, slews to %.0f deg/s): extrapolated; drive the calibration over the working range "
                 "(docs/pose.md)\n",
                 a.recording.c_str(), 100.0 * static_cast<double>(r.q2_extrapolated) / static_cast<double>(r.angle_rows),
                 100.0 * static_cast<double>(r.q3_extrapolated) / static_cast<double>(r.angle_rows), r.q2_min_deg,
                 r.q2_max_deg, r.q3_min_deg, r.q3_max_deg, e.q2_min_rad * 57.29577951308232,
                 e.q2_max_rad * 57.29577951308232, e.q3_min_rad * 57.29577951308232,
                 e.q3_max_rad * 57.29577951308232, e.slew_rate_max_radps * 57.29577951308232);
  }
  if (!r.q2_error_deg.empty()) {
    // Section 4.3.3: eq. 7 errors, mean, RMSE, max, percentiles.
    const auto s2 = boomsense::timing::compute_error_stats(r.q2_error_deg);
    const auto s3 = boomsense::timing::compute_error_stats(r.q3_error_deg);
    std::printf("error vs CAN (deg)   mean    rmse     max  |e|p95  |e|p99     p25     p50     p75\n");
    for (const auto& [name, e] : {std::pair{"q2 lift    ", s2}, std::pair{"q3 transfer", s3}})
      std::printf("%s      %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f %7.3f\n", name, e.mean, e.rmse, e.max_abs,
                  e.abs_p95, e.abs_p99, e.p25, e.p50, e.p75);
  }
}

void add_replay_command(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  auto* cmd = app.add_subcommand("replay", "Run a recording through the estimator: joint angles and impacts");
  cmd->add_option("--config", args->config, "Crane TOML ([units], geometry)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calib", args->calib, "Calibration directory")->required();
  auto* angles = cmd->add_option("--angles", args->angles, "Write joint angles to A.csv (time_s,q2_deg,q3_deg)");
  cmd->add_flag("--angle-quality", args->angle_quality,
                "A.csv gains q2_quality,q3_quality after the angles: ok, or extrapolated outside the calibrated "
                "envelope (calib pose's; docs/pose.md); needs --angles")
      ->needs(angles);
  cmd->add_option("--impacts", args->impacts,
                  "Write impacts to E.csv (time_s,primary_unit,span,position,magnitude_ms2)");
  cmd->add_option("--can", args->can, "ECU reference (candump -l): extension for impact location, error statistics")
      ->check(CLI::ExistingFile);
  cmd->add_option("--levels", args->levels,
                  "This session's digital-level readings (time_s,segment,inclination_deg at its rests, as calib pose "
                  "--levels reads them): re-zero the joint angles from them; needs a calibration of calib pose "
                  "--levels (docs/pose.md)")
      ->check(CLI::ExistingFile);
  cmd->add_flag(
      "--no-slew-compensation", args->no_slew_compensation,
      "Do not subtract the joints' rigid-body acceleration (slew, lift, transfer; the design document's behaviour)");
  boomsense::tool::add_attitude_option(*cmd, args->attitude);
  boomsense::tool::add_pipeline_option(*cmd, args->pipeline);
  cmd->add_option("recording", args->recording, "REC.tsv")->required()->check(CLI::ExistingFile);
  cmd->footer(
      "Example:\n  boomsense replay --config config/crane.toml --calib calib --angles a.csv --impacts e.csv run.tsv");
  cmd->callback([args] { run_replay(*args); });
}

BOOMSENSE_REGISTER_COMMAND("replay", add_replay_command);

}  // namespace
