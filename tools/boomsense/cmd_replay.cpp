// `boomsense replay --config CRANE.toml --calib DIR [--angles A.csv]
//  [--impacts E.csv] [--can CAN.log] REC.tsv` (INTERFACES section 5): the
// recording through the same pipeline the live client runs.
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

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct ReplayArgs {
  bool no_slew_compensation = false;
  std::string attitude = "improved";
  std::string config, calib, angles, impacts, can, recording;
};

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

void run(const ReplayArgs& a) {
  const bt::OfflineInputs in = bt::load_offline_inputs(a.config, a.calib);
  if (!a.angles.empty() && !in.pose)
    throw std::runtime_error(bp::pose_calibration_path(a.calib).string() +
                             ": missing (run `boomsense calib pose` first); --angles needs it");
  if (!a.impacts.empty() && !in.impacts)
    throw std::runtime_error(bp::impact_calibration_path(a.calib).string() +
                             ": missing (run `boomsense calib impacts` first); --impacts needs it");
  std::optional<boomsense::can::ReferenceLog> ref;
  if (!a.can.empty()) ref = bt::load_reference_or_throw(a.can);

  const std::vector<std::filesystem::path> inputs{a.config, a.recording, a.can.empty() ? a.recording : a.can};
  File angles_out, impacts_out;
  if (!a.angles.empty()) {
    angles_out.reset(bt::open_output(a.angles, inputs));
    std::fprintf(angles_out.get(), "time_s,q2_deg,q3_deg\n");
  }
  if (!a.impacts.empty()) {
    impacts_out.reset(bt::open_output(a.impacts, inputs));
    std::fprintf(impacts_out.get(), "time_s,primary_unit,span,position,magnitude_ms2\n");
  }

  bp::PipelineParams params;
  params.compensate_slew = !a.no_slew_compensation;
  if (a.attitude == "paper") params.attitude = boomsense::attitude::paper_params();
  if (a.attitude == "broad") params.attitude = boomsense::attitude::improved_params();
  params.detect_impacts = in.impacts.has_value();
  bp::Pipeline pipe(in.crane, in.imu, in.pose, in.impacts, params);
  std::vector<double> err_q2, err_q3;
  uint64_t angle_rows = 0, impact_rows = 0;
  pipe.on_angles = [&](const bp::AngleOutput& o) {
    if (std::isnan(o.q2_rad)) return;
    ++angle_rows;
    if (angles_out) std::fprintf(angles_out.get(), "%.6f,%.4f,%.4f\n", o.t_s, o.q2_rad / kDeg, o.q3_rad / kDeg);
    if (ref) {
      if (auto r = ref->series.at(o.t_s)) {
        err_q2.push_back((o.q2_rad - r->q2_rad) / kDeg);
        err_q3.push_back((o.q3_rad - r->q3_rad) / kDeg);
      }
    }
  };
  pipe.on_impact = [&](const bp::ImpactOutput& o) {
    ++impact_rows;
    if (impacts_out)
      std::fprintf(impacts_out.get(), "%.6f,%d,%d,%.4f,%.3f\n", o.event.time_s, o.event.primary_unit, o.location.span,
                   o.location.position, o.event.magnitude_mps2);
  };
  const bt::RunSummary sum = bt::run_recording(pipe, a.recording, ref ? &ref->series : nullptr);
  if (!a.angles.empty()) bt::require_angle_units(pipe, in, a.recording);

  const auto& st = pipe.stats();
  std::printf("replay: %llu frames, %llu unknown serial, %llu duplicates, %llu out of order\n",
              static_cast<unsigned long long>(sum.rows), static_cast<unsigned long long>(st.unknown_serial),
              static_cast<unsigned long long>(st.duplicates), static_cast<unsigned long long>(st.out_of_order));
  std::printf("replay: %llu joint-angle rows, %llu impacts (%llu events rejected as non-impacts)\n",
              static_cast<unsigned long long>(angle_rows), static_cast<unsigned long long>(impact_rows),
              static_cast<unsigned long long>(st.rejected_impacts));
  if (!err_q2.empty()) {
    // Section 4.3.3: eq. 7 errors, mean, RMSE, max, percentiles.
    const auto s2 = boomsense::timing::compute_error_stats(err_q2);
    const auto s3 = boomsense::timing::compute_error_stats(err_q3);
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
  cmd->add_option("--angles", args->angles, "Write joint angles to A.csv (time_s,q2_deg,q3_deg)");
  cmd->add_option("--impacts", args->impacts,
                  "Write impacts to E.csv (time_s,primary_unit,span,position,magnitude_ms2)");
  cmd->add_option("--can", args->can, "ECU reference (candump -l): extension for impact location, error statistics")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-slew-compensation", args->no_slew_compensation,
                "Do not subtract the slew's centripetal acceleration (the design document's behaviour)");
  cmd->add_option("--attitude", args->attitude, "Attitude filter: improved (default; 1 s low-pass for cranes), broad (improved with the 3 s low-pass tuned on BROAD) or paper (Hyyti and Visala 2015 as published)")
      ->check(CLI::IsMember({"improved", "broad", "paper"}));
  cmd->add_option("recording", args->recording, "REC.tsv")->required()->check(CLI::ExistingFile);
  cmd->footer("Example:\n  boomsense replay --config config/crane.toml --calib calib --angles a.csv --impacts e.csv run.tsv");
  cmd->callback([args] { run(*args); });
}

BOOMSENSE_REGISTER_COMMAND("replay", add_replay_command);

}  // namespace
