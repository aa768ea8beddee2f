// `boomsense calib impacts --config CRANE.toml --calib DIR --reference REF.csv
//  REC.tsv` (INTERFACES section 5): fits the impact locator from a row of
// strikes with reference positions. The detector runs over the session, its
// events are paired with the reference strikes, and the locator (ours in its
// variants, or the design document's rules of section 4.4.2) is chosen by
// leave-one-series-out cross-validation (docs/impacts.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "command_registry.hpp"
#include "impact_reference.hpp"
#include "offline.hpp"

namespace {

namespace bt = boomsense::tool;
namespace bp = boomsense::pipeline;
namespace bi = boomsense::impacts;

struct Args {
  std::string config, calib, reference, recording, can, method = "auto", detector = "band";
  double tolerance_s = 0.05;
};

void run(const Args& a) {
  const bt::OfflineInputs in = bt::load_offline_inputs(a.config, a.calib, {true, false});
  std::vector<bt::ReferenceStrike> strikes = bt::read_impact_reference(a.reference);
  if (strikes.empty()) throw std::runtime_error(a.reference + ": no strikes");
  std::stable_sort(strikes.begin(), strikes.end(),
                   [](const bt::ReferenceStrike& x, const bt::ReferenceStrike& y) { return x.time_s < y.time_s; });
  std::optional<boomsense::can::ReferenceLog> ref;
  if (!a.can.empty()) ref = bt::load_reference_or_throw(a.can);

  bp::PipelineParams params;
  params.detect_impacts = true;
  params.detector = a.detector == "design-document" ? bp::DetectorKind::kDesignDocument : bp::DetectorKind::kBand;
  bp::Pipeline pipe(in.crane, in.imu, in.pose, std::nullopt, params);
  std::vector<bi::ImpactEvent> events;
  std::vector<double> span2_lengths;
  pipe.on_impact_event = [&](const bi::ImpactEvent& e, std::optional<double> span2_length_m) {
    events.push_back(e);
    span2_lengths.push_back(span2_length_m.value_or(0.0));
  };
  const bt::RunSummary sum = bt::run_recording(pipe, a.recording, ref ? &*ref : nullptr);
  for (const auto& s : strikes)
    if (s.time_s < sum.first_recv_s - 1.0 || s.time_s > sum.last_recv_s + 1.0)
      throw std::runtime_error(a.reference + ":" + std::to_string(s.line) + ": strike time " + std::to_string(s.time_s) +
                               " is outside the recording " + a.recording);
  for (int unit = 1; unit <= 6; ++unit)
    if (pipe.unit(unit).frames == 0)
      std::fprintf(stderr, "calib impacts: warning: %s: no frames from unit %d; it takes no part in location\n",
                   a.recording.c_str(), unit);
  if (!ref)
    std::fprintf(stderr,
                 "calib impacts: note: no ECU log (--can): span 2's travel time is fitted per series and followed "
                 "live from the events that cross span 2\n");

  std::vector<double> times;
  for (const auto& e : events) times.push_back(e.time_s);
  const std::vector<int> pairs = bt::pair_events(strikes, times, a.tolerance_s);
  std::vector<double> strike_times;
  for (const auto& s : strikes) strike_times.push_back(s.time_s);
  const std::vector<int> series = bi::series_from_times(strike_times);
  std::vector<bi::CalibrationStrike> cal_strikes;
  std::vector<bool> paired_event(events.size(), false);
  std::array<int, bi::kSpanCount> per_span{};
  int missed = 0;
  for (size_t i = 0; i < strikes.size(); ++i) {
    if (pairs[i] < 0) {
      ++missed;
      if (missed <= 5)
        std::fprintf(stderr, "calib impacts: warning: %s:%d: no event detected within %.0f ms of the strike at %.3f\n",
                     a.reference.c_str(), strikes[i].line, a.tolerance_s * 1e3, strikes[i].time_s);
      continue;
    }
    const auto k = static_cast<size_t>(pairs[i]);
    paired_event[k] = true;
    bi::CalibrationStrike c;
    c.event = events[k];
    c.span = strikes[i].span;
    c.position = strikes[i].position;
    c.series = series[i];
    c.span2_length_m = span2_lengths[k];
    cal_strikes.push_back(c);
    ++per_span[static_cast<size_t>(c.span - 1)];
  }
  if (missed > 5) std::fprintf(stderr, "calib impacts: warning: %d strikes in all had no detected event\n", missed);
  for (int k = 1; k <= bi::kSpanCount; ++k)
    if (per_span[static_cast<size_t>(k - 1)] == 0)
      std::fprintf(stderr,
                   "calib impacts: warning: no paired strike on span %d: its travel time and attenuation are not "
                   "measured and stay near 0 (strikes there will be placed at its ends)\n",
                   k);

  bi::SelectionParams sp;
  if (a.method == "design-document") sp.candidates = {{bi::LocatorKind::kDesignDocument, {}}};
  if (a.method == "wave") {
    sp.candidates.erase(std::remove_if(sp.candidates.begin(), sp.candidates.end(),
                                       [](const bi::LocatorCandidate& c) { return c.kind != bi::LocatorKind::kWave; }),
                        sp.candidates.end());
  }
  bi::LocatorSelection sel;
  try {
    sel = bi::select_locator(cal_strikes, sp);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(a.reference + " + " + a.recording + ": " + e.what() + " (" + std::to_string(missed) +
                             " of " + std::to_string(strikes.size()) + " strikes had no detected event); nothing written");
  }
  const bi::CandidateScore* chosen = nullptr;
  for (const auto& s : sel.scores)
    if (s.candidate.name() == sel.chosen.name()) chosen = &s;
  if (chosen && chosen->strikes > 0 && chosen->right_span * 2 < chosen->strikes)
    throw std::runtime_error(a.reference + " + " + a.recording + ": the best locator (" + sel.chosen.name() +
                             ") put only " + std::to_string(chosen->right_span) + " of " + std::to_string(chosen->strikes) +
                             " held-out strikes on the right span; refusing to write a calibration that cannot be "
                             "trusted (check the reference times and spans)");

  bp::ImpactCalibration cal;
  cal.detector = params.detector;
  cal.band = params.band_detector;
  cal.design_document_detector = params.design_document_detector;
  cal.locator = sel.locator;
  nlohmann::json report = {{"series", sel.series}, {"strikes_paired", cal_strikes.size()}, {"strikes_missed", missed},
                           {"events", events.size()}, {"chosen", sel.chosen.name()}, {"reason", sel.reason},
                           {"max_cost", sel.max_cost}};
  nlohmann::json cands = nlohmann::json::array();
  for (const auto& s : sel.scores)
    cands.push_back({{"name", s.candidate.name()}, {"held_out", s.strikes}, {"right_span", s.right_span},
                     {"rejected", s.rejected}, {"mae_span", s.mae_span}, {"failed", s.failed}});
  report["candidates"] = cands;
  // Events away from every reference strike: markers, baits, motion. How
  // many the calibrated locator would report (a false-detection estimate).
  int unpaired = 0, would_report = 0;
  for (size_t k = 0; k < events.size(); ++k) {
    if (paired_event[k]) continue;
    ++unpaired;
    if (cal.locator.locate(events[k], bi::LocatorContext{}).located) ++would_report;
  }
  report["unpaired_events"] = unpaired;
  report["unpaired_events_reported"] = would_report;
  cal.selection = report;

  std::filesystem::create_directories(a.calib);
  const auto path = bp::impact_calibration_path(a.calib);
  bp::write_impact_calibration(cal, path);

  std::printf("calib impacts: %s: %zu strikes paired in %d series, %d missed, %zu events detected (%s detector)\n",
              path.c_str(), cal_strikes.size(), sel.series, missed, events.size(), a.detector.c_str());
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
  if (sel.locator.wave()) {
    std::printf("calib impacts: position within the span (held-out MAE: model / regression / mean -> used):\n");
    for (int k = 1; k <= bi::kSpanCount; ++k) {
      const auto& e = sel.position_error[static_cast<size_t>(k - 1)];
      const bi::PositionMode m = sel.position_mode[static_cast<size_t>(k - 1)];
      std::printf("  span %d: %.3f / %.3f / %.3f -> %s\n", k, e[0], e[1], e[2],
                  m == bi::PositionMode::kModel ? "model" : m == bi::PositionMode::kRegression ? "regression" : "mean");
    }
  }
  if (const auto& w = sel.locator.wave()) {
    const auto& f = w->fit_result();
    std::printf("calib impacts: span travel (ms)");
    for (double t : f.travel_s) std::printf(" %.2f", t * 1e3);
    std::printf(", unit latency (ms)");
    for (double d : f.delay_s) std::printf(" %.2f", d * 1e3);
    std::printf(", pick noise %.2f ms + %.1f ms/snr, reject above cost %.2f\n", f.timing_sigma0_s * 1e3,
                f.timing_sigma_snr_s * 1e3, f.max_cost);
  }
  std::printf("calib impacts: %d events away from the reference strikes, %d of them would be reported\n", unpaired,
              would_report);
}

void add_calib_impacts_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  auto* cmd = bt::subcommand_group(app, "calib", "Calibrations: imu, pose, impacts")
                  ->add_subcommand("impacts", "Fit the impact locator from strikes along the boom with reference positions");
  cmd->add_option("--config", args->config, "Crane TOML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calib", args->calib, "Calibration directory (impacts.json is written there)")->required();
  cmd->add_option("--reference", args->reference, "REF.csv: time_s,span,position")->required()->check(CLI::ExistingFile);
  cmd->add_option("--can", args->can, "ECU reference (candump -l) for the extension length")->check(CLI::ExistingFile);
  cmd->add_option("--method", args->method,
                  "Locator: auto (cross-validation picks; default), wave (ours only) or design-document (section 4.4.2)")
      ->check(CLI::IsMember({"auto", "wave", "design-document"}));
  cmd->add_option("--detector", args->detector,
                  "Detector: band (ours; default) or design-document (section 4.4.1 thresholds)")
      ->check(CLI::IsMember({"band", "design-document"}));
  cmd->add_option("--tolerance", args->tolerance_s, "Pairing window between event and reference (s)")
      ->check(CLI::Range(0.001, 1.0));
  cmd->add_option("recording", args->recording, "REC.tsv of the strike session")->required()->check(CLI::ExistingFile);
  cmd->callback([args] { run(*args); });
}

BOOMSENSE_REGISTER_COMMAND("calib impacts", add_calib_impacts_command);

}  // namespace
