#include "boomsense/offline/impact_session.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace boomsense::offline {

ImpactSessionReport fit_impacts(const DetectedEvents& detected, const std::vector<report::ReferenceStrike>& strikes_in,
                                const ImpactSessionParams& params, const pipeline::PipelineParams& pipeline_params) {
  std::vector<report::ReferenceStrike> strikes = strikes_in;
  std::stable_sort(strikes.begin(), strikes.end(),
                   [](const report::ReferenceStrike& a, const report::ReferenceStrike& b) { return a.t_s < b.t_s; });
  ImpactSessionReport rep;
  rep.events = detected.events.size();
  std::vector<double> times, strike_times;
  for (const auto& e : detected.events) times.push_back(e.time_s);
  for (const auto& s : strikes) strike_times.push_back(s.t_s);
  // Pairing as the report scores it (report::pair_by_time: most pairs, then
  // least total |dt|), on the events in time order.
  std::vector<size_t> by_time(times.size());
  std::iota(by_time.begin(), by_time.end(), size_t{0});
  std::stable_sort(by_time.begin(), by_time.end(), [&](size_t x, size_t y) { return times[x] < times[y]; });
  std::vector<double> sorted_times;
  for (size_t k : by_time) sorted_times.push_back(times[k]);
  std::vector<int> pairs = report::pair_by_time(strike_times, sorted_times, params.tolerance_s);
  for (int& p : pairs)
    if (p >= 0) p = static_cast<int>(by_time[static_cast<size_t>(p)]);
  const std::vector<int> series = impacts::series_from_times(strike_times);
  std::vector<impacts::CalibrationStrike> cal_strikes;
  std::vector<bool> paired_event(detected.events.size(), false);
  std::array<int, impacts::kSpanCount> per_span{};
  for (size_t i = 0; i < strikes.size(); ++i) {
    if (pairs[i] < 0) {
      ++rep.missed;
      if (rep.missed_lines.size() < 5) rep.missed_lines.push_back(strikes[i].line);
      continue;
    }
    const auto k = static_cast<size_t>(pairs[i]);
    paired_event[k] = true;
    impacts::CalibrationStrike c;
    c.event = detected.events[k];
    c.span = strikes[i].span;
    c.position = strikes[i].position;
    c.series = series[i];
    c.span2_length_m = k < detected.span2_length_m.size() ? detected.span2_length_m[k] : 0.0;
    cal_strikes.push_back(c);
    if (c.span >= 1 && c.span <= impacts::kSpanCount) ++per_span[static_cast<size_t>(c.span - 1)];
  }
  rep.paired = cal_strikes.size();
  for (int k = 1; k <= impacts::kSpanCount; ++k)
    if (per_span[static_cast<size_t>(k - 1)] == 0) rep.spans_without_strikes.push_back(k);

  impacts::SelectionParams sp;
  if (params.locator == LocatorChoice::kDesignDocument) sp.candidates = {{impacts::LocatorKind::kDesignDocument, {}}};
  if (params.locator == LocatorChoice::kWave)
    std::erase_if(sp.candidates,
                  [](const impacts::LocatorCandidate& c) { return c.kind != impacts::LocatorKind::kWave; });
  const std::string counted =
      " (" + std::to_string(rep.missed) + " of " + std::to_string(strikes.size()) + " strikes had no detected event)";
  try {
    rep.selection = impacts::select_locator(cal_strikes, sp);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + counted + "; nothing written");
  }
  for (const auto& s : rep.selection.scores)
    if (s.candidate.name() == rep.selection.chosen.name() && s.strikes > 0 &&
        s.right_span < params.min_held_out_right * s.strikes)
      throw std::runtime_error("the best locator (" + s.candidate.name() + ") put only " +
                               std::to_string(s.right_span) + " of " + std::to_string(s.strikes) +
                               " held-out strikes on the right span; refusing to write a calibration that cannot be "
                               "trusted (check the reference's times and spans)" +
                               counted);
  pipeline::ImpactCalibration& cal = rep.calibration;
  cal.detector = params.detector;
  cal.band = pipeline_params.band_detector;
  cal.design_document_detector = pipeline_params.design_document_detector;
  cal.locator = rep.selection.locator;
  // Events away from every reference strike: markers, baits, motion. How
  // many the calibrated locator would report (a false-detection estimate).
  for (size_t k = 0; k < detected.events.size(); ++k) {
    if (paired_event[k]) continue;
    ++rep.unpaired_events;
    if (cal.locator.locate(detected.events[k], impacts::LocatorContext{}).located) ++rep.unpaired_reported;
  }
  nlohmann::json report = {{"series", rep.selection.series},
                           {"strikes_paired", rep.paired},
                           {"strikes_missed", rep.missed},
                           {"events", rep.events},
                           {"chosen", rep.selection.chosen.name()},
                           {"reason", rep.selection.reason},
                           {"max_cost", rep.selection.max_cost},
                           {"unpaired_events", rep.unpaired_events},
                           {"unpaired_events_reported", rep.unpaired_reported}};
  nlohmann::json cands = nlohmann::json::array();
  for (const auto& s : rep.selection.scores)
    cands.push_back({{"name", s.candidate.name()},
                     {"held_out", s.strikes},
                     {"right_span", s.right_span},
                     {"rejected", s.rejected},
                     {"mae_span", s.mae_span},
                     {"failed", s.failed}});
  report["candidates"] = cands;
  cal.selection = report;
  return rep;
}

ImpactSessionReport fit_impact_session(const calibration_files::PipelineInputs& in,
                                       const std::filesystem::path& recording,
                                       const std::vector<report::ReferenceStrike>& strikes,
                                       const std::filesystem::path& strikes_path,
                                       const crane::JointReferenceSeries* reference, const ImpactSessionParams& params,
                                       const pipeline::PipelineParams& pipeline_params, const WarningSink& warn,
                                       const ReplayProgress& progress) {
  if (strikes.empty()) throw std::runtime_error(strikes_path.string() + ": no strikes");
  pipeline::PipelineParams pp = pipeline_params;
  pp.detect_impacts = true;
  pp.detector = params.detector;
  pipeline::Pipeline pipe(in.crane, in.imu, in.pose, std::nullopt, pp);
  DetectedEvents detected;
  pipe.on_impact_event = [&](const impacts::ImpactEvent& e, std::optional<double> span2_length_m) {
    detected.events.push_back(e);
    detected.span2_length_m.push_back(span2_length_m.value_or(0.0));
  };
  const ReplaySummary sum = replay_recording(pipe, recording, reference, progress);
  if (const auto what = describe_dropped(pipe.stats(), recording); what && warn) warn(*what);
  for (const auto& s : strikes)
    if (s.t_s < sum.first_recv_s - 1.0 || s.t_s > sum.last_recv_s + 1.0)
      throw std::runtime_error(strikes_path.string() + ":" + std::to_string(s.line) + ": strike time " +
                               std::to_string(s.t_s) + " is outside the recording " + recording.string());
  if (warn) {
    for (int unit = 1; unit <= 6; ++unit)
      if (pipe.unit(unit).frames == 0)
        warn(recording.string() + ": no frames from unit " + std::to_string(unit) + "; it takes no part in location");
    if (!reference)
      warn(
          "no ECU log (--can): span 2's travel time is fitted per series and followed live from the events that "
          "cross span 2");
  }
  ImpactSessionReport rep;
  try {
    rep = fit_impacts(detected, strikes, params, pp);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(strikes_path.string() + " + " + recording.string() + ": " + e.what());
  }
  rep.stats = pipe.stats();
  if (warn) {
    for (int line : rep.missed_lines)
      warn(strikes_path.string() + ":" + std::to_string(line) + ": no event detected within " +
           std::to_string(static_cast<int>(std::lround(params.tolerance_s * 1e3))) + " ms of this strike");
    if (rep.missed > static_cast<int>(rep.missed_lines.size()))
      warn(std::to_string(rep.missed) + " strikes in all had no detected event");
    for (int k : rep.spans_without_strikes)
      warn("no paired strike on span " + std::to_string(k) +
           ": its travel time and attenuation are not measured and stay near 0 (strikes there will be placed at its "
           "ends)");
  }
  return rep;
}

}  // namespace boomsense::offline
