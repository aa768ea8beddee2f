// `boomsense calib impacts --config CRANE.toml --calib DIR --reference REF.csv
//  REC.tsv` (INTERFACES section 5): fits the impact locators (design document
// section 4.4.2 and ours, docs/impacts.md) from a row of strikes with
// reference positions.
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "command_registry.hpp"
#include "impact_reference.hpp"
#include "offline.hpp"

namespace {

namespace bt = boomsense::tool;
namespace bp = boomsense::pipeline;
namespace bi = boomsense::impacts;

struct Args {
  std::string config, calib, reference, recording, can, method = "wave";
  double tolerance_s = 0.05;
};

void run(const Args& a) {
  const bt::OfflineInputs in = bt::load_offline_inputs(a.config, a.calib);
  const std::vector<bt::ReferenceStrike> strikes = bt::read_impact_reference(a.reference);
  if (strikes.empty()) throw std::runtime_error(a.reference + ": no strikes");
  std::optional<boomsense::can::ReferenceLog> ref;
  if (!a.can.empty()) ref = bt::load_reference_or_throw(a.can);

  bp::PipelineParams params;
  params.detect_impacts = true;
  bp::Pipeline pipe(in.crane, in.imu, in.pose, std::nullopt, params);
  std::vector<bi::ImpactEvent> events;
  std::vector<bi::BoomArc> arcs;
  pipe.on_impact_event = [&](const bi::ImpactEvent& e, const bi::BoomArc& arc) {
    events.push_back(e);
    arcs.push_back(arc);
  };
  const bt::RunSummary sum = bt::run_recording(pipe, a.recording, ref ? &ref->series : nullptr);
  for (const auto& s : strikes)
    if (s.time_s < sum.first_recv_s - 1.0 || s.time_s > sum.last_recv_s + 1.0)
      throw std::runtime_error(a.reference + ":" + std::to_string(s.line) + ": strike time " + std::to_string(s.time_s) +
                               " is outside the recording " + a.recording);
  for (int unit = 1; unit <= 6; ++unit)
    if (pipe.unit(unit).frames == 0)
      std::fprintf(stderr, "calib impacts: warning: %s: no frames from unit %d; it takes no part in location\n",
                   a.recording.c_str(), unit);

  std::vector<double> times;
  for (const auto& e : events) times.push_back(e.time_s);
  const std::vector<int> pairs = bt::pair_events(strikes, times, a.tolerance_s);
  std::vector<bi::CalibrationStrike> cal_strikes;
  int missed = 0;
  for (size_t i = 0; i < strikes.size(); ++i) {
    if (pairs[i] < 0) {
      ++missed;
      continue;
    }
    bi::CalibrationStrike c;
    c.event = events[static_cast<size_t>(pairs[i])];
    c.arc = arcs[static_cast<size_t>(pairs[i])];
    c.span = strikes[i].span;
    c.position = strikes[i].position;
    cal_strikes.push_back(c);
  }
  bp::ImpactCalibration cal;
  cal.method = a.method;
  try {
    cal.wave = bi::WaveLocator::fit(cal_strikes);
    cal.design_document = bi::DesignDocumentLocator::fit(cal_strikes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(a.reference + " + " + a.recording + ": " + e.what() + " (" + std::to_string(missed) +
                             " of " + std::to_string(strikes.size()) + " strikes had no detected event)");
  }
  std::filesystem::create_directories(a.calib);
  const auto path = bp::impact_calibration_path(a.calib);
  bp::write_impact_calibration(cal, path);

  int right_wave = 0, right_dd = 0;
  for (const auto& c : cal_strikes) {
    right_wave += cal.wave.locate(c.event, c.arc).span == c.span ? 1 : 0;
    right_dd += cal.design_document->locate(c.event).span == c.span ? 1 : 0;
  }
  const auto& m = cal.wave.model();
  std::printf("calib impacts: %s: %zu strikes paired, %d missed, %zu events detected\n", path.c_str(),
              cal_strikes.size(), missed, events.size());
  std::printf("calib impacts: wave model (%s onsets): slowness per span (ms/m)", m.onset == bi::OnsetKind::kRelative ? "relative" : "threshold");
  for (double p : m.slowness_s_per_m) std::printf(" %.3f", p * 1e3);
  std::printf(", fit rms %.3f ms, reject above %.3f ms\n", m.fit_rms_s * 1e3, m.residual_limit_s * 1e3);
  std::printf("calib impacts: in-sample right span: wave %d/%zu, design document %d/%zu (fit and scored on the same strikes)\n",
              right_wave, cal_strikes.size(), right_dd, cal_strikes.size());
}

void add_calib_impacts_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* cmd = bt::subcommand_group(app, "calib", "Calibrations: imu, pose, impacts")
                  ->add_subcommand("impacts", "Fit the impact locator from strikes along the boom with reference positions");
  cmd->add_option("--config", args->config, "Crane TOML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calib", args->calib, "Calibration directory (impacts.json is written there)")->required();
  cmd->add_option("--reference", args->reference, "REF.csv: time_s,span,position")->required()->check(CLI::ExistingFile);
  cmd->add_option("--can", args->can, "ECU reference (candump -l) for the extension length")->check(CLI::ExistingFile);
  cmd->add_option("--method", args->method, "Locator replay reports: wave (default) or design-document")
      ->check(CLI::IsMember({"wave", "design-document"}));
  cmd->add_option("--tolerance", args->tolerance_s, "Pairing window between event and reference (s)");
  cmd->add_option("recording", args->recording, "REC.tsv of the strike session")->required()->check(CLI::ExistingFile);
  cmd->callback([args] { run(*args); });
}

BOOMSENSE_REGISTER_COMMAND("calib impacts", add_calib_impacts_command);

}  // namespace
