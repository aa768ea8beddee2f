// `boomsense calib impacts`: the impact calibration (docs/impacts.md) from a
// strike session and the strikes' reference (REF.csv, INTERFACES section 5).
//
// The session runs through the pipeline with the detector on (ours, or the
// design document's) and no impact calibration; every detected event is
// kept, with span 2's length where an ECU log gives the extension. Each
// reference strike (in time order) is paired with the nearest event within
// the tolerance, an event pairing at most one strike; the strikes form series
// (impacts::series_from_times), and the locator is chosen by
// leave-one-series-out cross-validation (impacts::select_locator).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/impacts/locator_selection.hpp"
#include "boomsense/offline/replay.hpp"
#include "boomsense/report/evaluation.hpp"

namespace boomsense::offline {

enum class LocatorChoice { kAuto, kWave, kDesignDocument };

struct ImpactSessionParams {
  double tolerance_s = 0.05;  // pairing window of a strike and an event [s]
  LocatorChoice locator = LocatorChoice::kAuto;
  pipeline::DetectorKind detector = pipeline::DetectorKind::kBand;
  // A calibration whose chosen locator puts fewer held-out strikes than this
  // share on the right span is refused (nothing written).
  double min_held_out_right = 0.5;
};

// Every detected event, and span 2's length at it (0: not known).
struct DetectedEvents {
  std::vector<impacts::ImpactEvent> events;
  std::vector<double> span2_length_m;
};

struct ImpactSessionReport {
  pipeline::ImpactCalibration calibration;
  pipeline::PipelineStats stats;  // of the session's replay (frames the pipeline did not use)
  impacts::LocatorSelection selection;
  size_t events = 0;              // detected in the session
  size_t paired = 0;              // strikes with an event
  int missed = 0;                 // strikes without one
  std::vector<int> missed_lines;  // their REF.csv lines (the first few)
  std::vector<int> spans_without_strikes;
  int unpaired_events = 0, unpaired_reported = 0;  // events away from every strike; those the locator would report
};

// Pairs, selects and fits. Throws std::runtime_error naming what is missing
// or why the fit cannot be trusted, with the count of strikes that had no event.
ImpactSessionReport fit_impacts(const DetectedEvents& detected, const std::vector<report::ReferenceStrike>& strikes,
                                const ImpactSessionParams& params, const pipeline::PipelineParams& pipeline_params);

using WarningSink = std::function<void(const std::string&)>;

// The whole of `calib impacts` but writing: replays the session, checks the
// strikes lie within it (PATH:LINE of REF.csv otherwise), warns about units
// without frames, strikes without events, spans without strikes and a
// missing ECU log, pairs, fits.
ImpactSessionReport fit_impact_session(const calibration_files::PipelineInputs& inputs,
                                       const std::filesystem::path& recording,
                                       const std::vector<report::ReferenceStrike>& strikes,
                                       const std::filesystem::path& strikes_path,
                                       const crane::JointReferenceSeries* reference, const ImpactSessionParams& params,
                                       const pipeline::PipelineParams& pipeline_params, const WarningSink& warn = {},
                                       const ReplayProgress& progress = {});

}  // namespace boomsense::offline
