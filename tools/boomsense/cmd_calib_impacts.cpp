// `boomsense calib impacts --config CRANE.toml --calib DIR --reference REF.csv
//  REC.tsv` (INTERFACES section 5): fits the impact locators (design document
// section 4.4.2 and ours, docs/impacts.md) from a row of strikes with
// reference positions (offline::fit_impact_session); this file parses the
// arguments and prints.
#include <cstdio>
#include <memory>
#include <optional>

#include "boomsense/can/reference.hpp"
#include "boomsense/offline/csv_files.hpp"
#include "boomsense/offline/impact_session.hpp"
#include "command_registry.hpp"
#include "offline.hpp"

namespace {

namespace bo = boomsense::offline;
namespace bi = boomsense::impacts;

struct Args {
  std::string config, calib, reference, recording, can, method = "wave";
  double tolerance_s = 0.05;
};

void run(const Args& a) {
  const auto in = boomsense::pipeline::load_pipeline_inputs(a.config, a.calib);
  const auto strikes = bo::read_strikes_csv(a.reference);
  std::optional<boomsense::can::ReferenceLog> ref;
  if (!a.can.empty()) ref = boomsense::can::load_reference_log(a.can, boomsense::can::load_reference_layout(a.config));
  bo::ImpactSessionParams params;
  params.method = *boomsense::pipeline::parse_locator_method(a.method);  // CLI checked the name
  params.tolerance_s = a.tolerance_s;
  const bo::ImpactSessionReport rep = bo::fit_impact_session(
      in, a.recording, strikes, a.reference, ref ? &ref->series : nullptr, params,
      [](const std::string& w) { std::fprintf(stderr, "calib impacts: warning: %s\n", w.c_str()); },
      boomsense::tool::progress_line(a.recording));
  std::filesystem::create_directories(a.calib);
  const auto path = boomsense::pipeline::impact_calibration_path(a.calib);
  boomsense::pipeline::write_impact_calibration(rep.calibration, path);

  const auto& m = rep.calibration.wave.model();
  std::printf("calib impacts: %s: %zu strikes paired, %d missed, %zu events detected\n", path.c_str(), rep.paired,
              rep.missed, rep.events);
  std::printf("calib impacts: wave model (%s onsets): slowness per span (ms/m)",
              m.onset == bi::OnsetKind::kRelative ? "relative" : "threshold");
  for (double p : m.slowness_s_per_m) std::printf(" %.3f", p * 1e3);
  std::printf(", fit rms %.3f ms, reject above %.3f ms\n", m.fit_rms_s * 1e3, m.residual_limit_s * 1e3);
  std::printf("calib impacts: in-sample right span: wave %d/%zu, design document %d/%zu (fit and scored on the same strikes)\n",
              rep.right_wave, rep.paired, rep.right_design_document, rep.paired);
}

void add_calib_impacts_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* cmd = boomsense::tool::subcommand_group(app, "calib", "Calibrations: imu, pose, impacts")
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
