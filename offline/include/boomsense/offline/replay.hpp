// Replay: a recording (INTERFACES section 2) and, optionally, the ECU's joint
// reference, through the one estimator pipeline, as `boomsense replay`,
// `calib pose` and `calib impacts` run it.
//
// Order: rows in file order (arrival order per unit, as the live client
// pushed them); a reference sample is pushed as soon as the rows' receive
// time has reached its time, before the row that passed it. That is the
// order in which the live client would have seen both. A `# path` comment
// (the client's measured minimum path delay of a unit) applies from where it
// stands in the file, as it did live; a recording without one is aligned
// without (INTERFACES section 2).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/offline/csv_files.hpp"
#include "boomsense/offline/session_rezero.hpp"
#include "boomsense/pipeline/pipeline.hpp"
#include "boomsense/protocol/recording.hpp"
#include "boomsense/timing/error_stats.hpp"

namespace boomsense::offline {

// Which attitude filter variant a command line asked for.
enum class AttitudeVariant { kCrane, kBroad, kPaper };

// Which methods a command runs: ours, or the design document's throughout,
// as written (the reference the benchmarks compare with: the paper's filter
// without motion compensation or filter start, the section 4.4.1 detector;
// docs/performance.md).
enum class PipelineChoice { kOurs, kDesignDocument };

// The pipeline parameters of the offline commands: the crane's attitude
// filter (pipeline::crane_attitude_params) unless another variant is asked
// for, motion compensation on unless switched off; kDesignDocument
// overrides both.
pipeline::PipelineParams offline_pipeline_params(AttitudeVariant attitude, bool compensate_motion,
                                                 PipelineChoice choice = PipelineChoice::kOurs);

struct ReplaySummary {
  uint64_t rows = 0;
  uint64_t references = 0;   // reference samples pushed
  uint64_t path_delays = 0;  // `# path` comments applied
  double first_recv_s = 0, last_recv_s = 0;
};

// Merges rows and reference samples by time into a pipeline.
class ReplayFeed {
 public:
  // `reference` may be null; it must outlive the feed.
  ReplayFeed(pipeline::Pipeline& pipeline, const crane::JointReferenceSeries* reference);

  void push(const protocol::RecordingRow& row);
  // A `# path` comment of the recording: that unit's path delay from here on.
  void push_path_delay(const protocol::PathDelayComment& comment);
  // End of input: the pipeline's finish().
  void finish();
  const ReplaySummary& summary() const { return summary_; }

 private:
  pipeline::Pipeline& pipeline_;
  const crane::JointReferenceSeries* reference_;
  size_t next_reference_ = 0;
  ReplaySummary summary_;
};

// Called every 65536 rows with the rows so far and the fraction of the file
// read (0..1), and once more with 1.0 at the end, for a progress line.
using ReplayProgress = std::function<void(uint64_t rows, double fraction)>;

// A whole recording file through a ReplayFeed. Throws protocol::RecordingError
// "PATH:LINE: what" on a bad line and std::runtime_error "PATH: no frames"
// for a recording without one.
ReplaySummary replay_recording(pipeline::Pipeline& pipeline, const std::filesystem::path& recording,
                               const crane::JointReferenceSeries* reference, const ReplayProgress& progress = {});

// "RECORDING: N of M frames not used: ..." when the pipeline left frames
// unused (out of order, receive time back, not finite); nullopt when none.
// Every command that replays says it (never a silent drop).
std::optional<std::string> describe_dropped(const pipeline::PipelineStats& stats,
                                            const std::filesystem::path& recording);

// Throws std::runtime_error naming the recording when unit 3, 4 or 5 (which
// the joint angles need) sent no frame.
void require_angle_units(const pipeline::Pipeline& pipeline, const crane::CraneConfig& crane,
                         const std::filesystem::path& recording);

// `boomsense replay`: A.csv and E.csv (INTERFACES section 5) through
// timing::CsvOutputFile (exact microseconds; written to a temporary file and
// renamed when the whole run succeeded, so a failed run leaves no output),
// and, with a reference, the error statistics of the angles against it.
struct ReplayJob {
  std::filesystem::path recording;
  std::filesystem::path angles_csv;   // empty: not written
  bool angle_quality = false;         // A.csv with the quality columns (kAnglesQualityCsvHeader)
  std::filesystem::path impacts_csv;  // empty: not written
  const crane::JointReferenceSeries* reference = nullptr;
  // This session's level readings (`--levels`): a first pass finds the
  // estimate at each, and the outputs come from a second with the betas
  // re-zeroed (session_rezero.hpp). Needs a pose.json with a level reference
  // (calib pose --levels, or --can with --levels).
  const std::vector<LevelReading>* levels = nullptr;
  std::string levels_name;                    // for messages
  std::vector<std::filesystem::path> inputs;  // never written to (config, recording, CAN log)
  pipeline::PipelineParams params;
};

struct ReplayResult {
  ReplaySummary run;
  pipeline::PipelineStats stats;
  uint64_t angle_rows = 0;   // joint-angle outputs with angles (pose calibrated)
  // Of those, outside the calibrated envelope (pose::check_envelope), and
  // the range the estimates spanned [deg].
  uint64_t q2_extrapolated = 0, q3_extrapolated = 0;
  double q2_min_deg = 1e9, q2_max_deg = -1e9, q3_min_deg = 1e9, q3_max_deg = -1e9;
  uint64_t impact_rows = 0;  // located impacts
  std::optional<SessionRezero> rezero;  // with job.levels: what the readings changed
  // Estimate - reference in degrees (eq. 7) at every angle output the
  // reference covers; empty without a reference.
  std::vector<double> q2_error_deg, q3_error_deg;
};

// One pass over a recording with the calibration `pose` (nothing written):
// every joint-angle output, in time order, for the level checks
// (session_rezero.hpp). Throws as replay_recording and require_angle_units.
std::vector<RezeroSample> estimate_pass(const calibration_files::PipelineInputs& inputs,
                                        const std::optional<pose::PoseCalibration>& pose,
                                        const std::filesystem::path& recording,
                                        const crane::JointReferenceSeries* reference, pipeline::PipelineParams params);

// Throws std::runtime_error naming the file: a missing pose.json when A.csv
// is asked for, a missing impacts.json when E.csv is, an output that is an
// input or cannot be created, a bad recording, a missing angle unit, and
// with job.levels a pose.json without a level reference or readings that
// leave a segment without a reading at a rest.
ReplayResult run_replay(const calibration_files::PipelineInputs& inputs, const std::filesystem::path& calib_dir,
                        const ReplayJob& job, const ReplayProgress& progress = {});

}  // namespace boomsense::offline
