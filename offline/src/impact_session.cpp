#include "boomsense/offline/impact_session.hpp"

#include <cmath>
#include <stdexcept>

namespace boomsense::offline {

std::vector<int> pair_events(const std::vector<report::ReferenceStrike>& strikes,
                             const std::vector<double>& event_times_s, double tolerance_s) {
  std::vector<int> pairs(strikes.size(), -1);
  std::vector<bool> used(event_times_s.size(), false);
  for (size_t i = 0; i < strikes.size(); ++i) {
    double best = tolerance_s;
    for (size_t e = 0; e < event_times_s.size(); ++e) {
      const double d = std::abs(event_times_s[e] - strikes[i].t_s);
      if (!used[e] && d <= best) {
        best = d;
        pairs[i] = static_cast<int>(e);
      }
    }
    if (pairs[i] >= 0) used[static_cast<size_t>(pairs[i])] = true;
  }
  return pairs;
}

ImpactSessionReport fit_impacts(const DetectedEvents& detected, const std::vector<report::ReferenceStrike>& strikes,
                                const ImpactSessionParams& params) {
  ImpactSessionReport rep;
  rep.events = detected.events.size();
  std::vector<double> times;
  times.reserve(detected.events.size());
  for (const auto& e : detected.events) times.push_back(e.time_s);
  const std::vector<int> pairs = pair_events(strikes, times, params.tolerance_s);
  std::vector<impacts::CalibrationStrike> cal_strikes;
  for (size_t i = 0; i < strikes.size(); ++i) {
    if (pairs[i] < 0) {
      ++rep.missed;
      continue;
    }
    impacts::CalibrationStrike c;
    c.event = detected.events[static_cast<size_t>(pairs[i])];
    c.arc = detected.arcs[static_cast<size_t>(pairs[i])];
    c.span = strikes[i].span;
    c.position = strikes[i].position;
    cal_strikes.push_back(c);
  }
  rep.paired = cal_strikes.size();
  pipeline::ImpactCalibration& cal = rep.calibration;
  cal.method = params.method;
  try {
    cal.wave = impacts::WaveLocator::fit(cal_strikes);
    cal.design_document = impacts::DesignDocumentLocator::fit(cal_strikes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string(e.what()) + " (" + std::to_string(rep.missed) + " of " +
                             std::to_string(strikes.size()) + " strikes had no detected event)");
  }
  for (const auto& c : cal_strikes) {
    rep.right_wave += cal.wave.locate(c.event, c.arc).span == c.span ? 1 : 0;
    rep.right_design_document += cal.design_document->locate(c.event).span == c.span ? 1 : 0;
  }
  return rep;
}

ImpactSessionReport fit_impact_session(const pipeline::PipelineInputs& in, const std::filesystem::path& recording,
                                       const std::vector<report::ReferenceStrike>& strikes,
                                       const std::filesystem::path& strikes_path,
                                       const crane::JointReferenceSeries* reference, const ImpactSessionParams& params,
                                       const WarningSink& warn, const ReplayProgress& progress) {
  if (strikes.empty()) throw std::runtime_error(strikes_path.string() + ": no strikes");
  pipeline::PipelineParams pp;
  pp.detect_impacts = true;
  pipeline::Pipeline pipe(in.crane, in.imu, in.pose, std::nullopt, pp);
  DetectedEvents detected;
  pipe.on_impact_event = [&](const impacts::ImpactEvent& e, const impacts::BoomArc& arc) {
    detected.events.push_back(e);
    detected.arcs.push_back(arc);
  };
  const ReplaySummary sum = replay_recording(pipe, recording, reference, progress);
  for (const auto& s : strikes)
    if (s.t_s < sum.first_recv_s - 1.0 || s.t_s > sum.last_recv_s + 1.0)
      throw std::runtime_error(strikes_path.string() + ":" + std::to_string(s.line) + ": strike time " +
                               std::to_string(s.t_s) + " is outside the recording " + recording.string());
  for (int unit = 1; unit <= 6; ++unit)
    if (pipe.unit(unit).frames == 0 && warn)
      warn(recording.string() + ": no frames from unit " + std::to_string(unit) + "; it takes no part in location");
  try {
    return fit_impacts(detected, strikes, params);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(strikes_path.string() + " + " + recording.string() + ": " + e.what());
  }
}

}  // namespace boomsense::offline
