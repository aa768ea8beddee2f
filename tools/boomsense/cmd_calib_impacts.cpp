// `boomsense calib impacts --config CRANE.toml --calib DIR --reference REF.csv
//  REC.tsv` (INTERFACES section 5): the impact calibration (docs/impacts.md):
// the detector over the session, its events paired with the reference
// strikes, the locator chosen by leave-one-series-out cross-validation
// (offline::fit_impact_session); this file parses the arguments and prints.
#include <cstdio>
#include <memory>
#include <optional>

#include "boomsense/can/reference.hpp"
#include "boomsense/cli/numeric.hpp"
#include "boomsense/offline/csv_files.hpp"
#include "boomsense/offline/impact_session.hpp"
#include "boomsense/protocol/files.hpp"
#include "command_registry.hpp"
#include "offline.hpp"

namespace {

namespace bo = boomsense::offline;
namespace bi = boomsense::impacts;

struct CalibImpactsArgs {
  std::string config, calib, reference, recording, can, method = "auto", detector = "band", pipeline = "ours";
  double tolerance_s = 0.05;
};

const char* mode_name(bi::PositionMode m) {
  return m == bi::PositionMode::kModel ? "model" : m == bi::PositionMode::kRegression ? "regression" : "mean";
}

void run_calib_impacts(const CalibImpactsArgs& a) {
  // impacts.json is not loaded: this replaces it, and a stale or broken one
  // must never block a new fit.
  const auto in = boomsense::calibration_files::load_pipeline_inputs(a.config, a.calib, {true, false});
  // Every input, refused as the output before the fit runs (and again when written).
  const auto path = boomsense::calibration_files::impact_calibration_path(a.calib);
  std::vector<std::filesystem::path> inputs = in.files;
  inputs.insert(inputs.end(), {a.recording, a.reference});
  if (!a.can.empty()) inputs.emplace_back(a.can);
  boomsense::protocol::refuse_input_as_output(path, inputs);
  const auto strikes = bo::read_strikes_csv(a.reference);
  std::optional<boomsense::can::ReferenceLog> ref;
  if (!a.can.empty())
    ref = boomsense::tool::load_reference(a.can, boomsense::can::load_reference_layout(a.config), "calib impacts");
  const bo::PipelineChoice choice = boomsense::tool::pipeline_choice(a.pipeline);
  bo::ImpactSessionParams params;
  params.tolerance_s = a.tolerance_s;
  params.locator = a.method == "wave"              ? bo::LocatorChoice::kWave
                   : a.method == "design-document" ? bo::LocatorChoice::kDesignDocument
                                                   : bo::LocatorChoice::kAuto;
  params.detector = a.detector == "design-document" ? boomsense::pipeline::DetectorKind::kDesignDocument
                                                    : boomsense::pipeline::DetectorKind::kBand;
  if (choice == bo::PipelineChoice::kDesignDocument) {
    params.locator = bo::LocatorChoice::kDesignDocument;
    params.detector = boomsense::pipeline::DetectorKind::kDesignDocument;
  }
  const bo::ImpactSessionReport rep = bo::fit_impact_session(
      in, a.recording, strikes, a.reference, ref ? &ref->series : nullptr, params,
      bo::offline_pipeline_params(bo::AttitudeVariant::kCrane, true, choice),
      [](const std::string& w) { std::fprintf(stderr, "calib impacts: warning: %s\n", w.c_str()); },
      boomsense::tool::progress_line(a.recording));
  std::filesystem::create_directories(a.calib);
  boomsense::calibration_files::write_impact_calibration(rep.calibration, path, inputs);

  const bi::LocatorSelection& sel = rep.selection;
  std::printf("calib impacts: %s: %zu strikes paired in %d series, %d missed, %zu events detected (%s detector)\n",
              path.c_str(), rep.paired, sel.series, rep.missed, rep.events,
              params.detector == boomsense::pipeline::DetectorKind::kBand ? "band" : "design-document");
  std::printf("calib impacts: leave-one-series-out     right span        MAE (span)\n");
  for (const auto& s : sel.scores) {
    if (s.failed) {
      std::printf("  %-36s not fitted: %s\n", s.candidate.name().c_str(), s.failure.c_str());
      continue;
    }
    std::printf("  %-36s %3d/%-3d %5.1f %%   %.3f%s\n", s.candidate.name().c_str(), s.right_span, s.strikes,
                s.strikes ? 100.0 * s.right_span / s.strikes : 0.0, s.mae_span,
                s.candidate.name() == sel.chosen.name() ? "   <- chosen" : "");
  }
  std::printf("calib impacts: chosen: %s\n", sel.reason.c_str());
  if (const auto& w = sel.locator.wave(); w && sel.chosen.kind == bi::LocatorKind::kWave) {
    std::printf("calib impacts: position within the span (held-out MAE: model / regression / mean -> used):\n");
    for (int k = 1; k <= bi::kSpanCount; ++k) {
      const auto& e = sel.position_error[static_cast<size_t>(k - 1)];
      std::printf("  span %d: %.3f / %.3f / %.3f -> %s\n", k, e[0], e[1], e[2],
                  mode_name(sel.position_mode[static_cast<size_t>(k - 1)]));
    }
    const auto& f = w->fit_result();
    std::printf("calib impacts: span travel (ms)");
    for (double t : f.travel_s) std::printf(" %.2f", t * 1e3);
    std::printf(", unit latency (ms)");
    for (double d : f.delay_s) std::printf(" %.2f", d * 1e3);
    std::printf(", pick noise %.2f ms + %.1f ms/snr, reject above cost %.2f\n", f.timing_sigma0_s * 1e3,
                f.timing_sigma_snr_s * 1e3, f.max_cost);
  }
  std::printf("calib impacts: %d events away from the reference strikes, %d of them would be reported\n",
              rep.unpaired_events, rep.unpaired_reported);
}

void add_calib_impacts_command(CLI::App& app) {
  auto args = std::make_shared<CalibImpactsArgs>();
  auto* cmd =
      boomsense::tool::subcommand_group(app, "calib", "Calibrations: imu, pose, impacts")
          ->add_subcommand("impacts", "Fit the impact locator from strikes along the boom with reference positions");
  cmd->add_option("--config", args->config, "Crane TOML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calib", args->calib, "Calibration directory (impacts.json is written there)")->required();
  cmd->add_option("--reference", args->reference, "REF.csv: time_s,span,position")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--can", args->can, "ECU reference (candump -l) for the extension length")->check(CLI::ExistingFile);
  cmd->add_option(
         "--method", args->method,
         "Locator: auto (cross-validation picks; default), wave (ours only) or design-document (section 4.4.2)")
      ->check(CLI::IsMember({"auto", "wave", "design-document"}));
  cmd->add_option("--detector", args->detector,
                  "Detector: band (ours; default) or design-document (section 4.4.1 thresholds)")
      ->check(CLI::IsMember({"band", "design-document"}));
  cmd->add_option("--tolerance", args->tolerance_s, "Pairing window between event and reference (s)")
      ->check(boomsense::cli::in_range(0.001, 1.0));
  boomsense::tool::add_pipeline_option(*cmd, args->pipeline);
  cmd->add_option("recording", args->recording, "REC.tsv of the strike session")->required()->check(CLI::ExistingFile);
  cmd->callback([args] { run_calib_impacts(*args); });
}

BOOMSENSE_REGISTER_COMMAND("calib impacts", add_calib_impacts_command);

}  // namespace
