// `boomsense calib impacts`: the impact locators (design document section
// 4.4.2 and ours, docs/impacts.md) from a strike session and the strikes'
// reference (REF.csv, INTERFACES section 5).
//
// The session runs through the pipeline with the detector on and no impact
// calibration; every detected event is kept with the boom's arcs at that
// moment. Each reference strike is paired with the nearest event within
// the tolerance (strikes in file order, an event pairs at most one strike);
// the paired events fit both locators.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/impacts/locator.hpp"
#include "boomsense/offline/replay.hpp"
#include "boomsense/report/evaluation.hpp"

namespace boomsense::offline {

// For each strike, the index of the event whose time lies within
// tolerance_s of it (nearest; -1 if none). Strikes are taken in their
// order; an event pairs at most one strike.
std::vector<int> pair_events(const std::vector<report::ReferenceStrike>& strikes,
                             const std::vector<double>& event_times_s, double tolerance_s);

struct ImpactSessionParams {
  double tolerance_s = 0.05;  // pairing window of a strike and an event [s]
  pipeline::LocatorMethod method = pipeline::LocatorMethod::kWave;  // the locator replay reports
};

// Every detected event with the arcs of the pose at that moment.
struct DetectedEvents {
  std::vector<impacts::ImpactEvent> events;
  std::vector<impacts::BoomArc> arcs;
};

struct ImpactSessionReport {
  pipeline::ImpactCalibration calibration;
  size_t events = 0;        // detected in the session
  size_t paired = 0;        // strikes with an event
  int missed = 0;           // strikes without one
  // In-sample right span (fitted and scored on the same strikes).
  int right_wave = 0, right_design_document = 0;
};

// Pairs and fits. Throws std::runtime_error (from a locator's fit) naming
// what is missing, with the count of strikes that had no event.
ImpactSessionReport fit_impacts(const DetectedEvents& detected, const std::vector<report::ReferenceStrike>& strikes,
                                const ImpactSessionParams& params);

using WarningSink = std::function<void(const std::string&)>;

// The whole of `calib impacts` but writing: replays the session, checks the
// strikes lie within it (PATH:LINE of REF.csv otherwise), warns about units
// without frames (they take no part in location), pairs, fits.
ImpactSessionReport fit_impact_session(const pipeline::PipelineInputs& inputs, const std::filesystem::path& recording,
                                       const std::vector<report::ReferenceStrike>& strikes,
                                       const std::filesystem::path& strikes_path,
                                       const crane::JointReferenceSeries* reference, const ImpactSessionParams& params,
                                       const WarningSink& warn = {}, const ReplayProgress& progress = {});

}  // namespace boomsense::offline
