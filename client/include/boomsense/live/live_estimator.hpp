// The client's online estimator (issue 9), the live model of issue 25:
// every recorded row goes through the one estimator pipeline
// (estimator/pipeline) as it arrives; the latest pose, the CAN reference,
// per-unit status and recent impacts are kept and handed out as the output
// contract of estimate.hpp (SI, base frame). The channels format it at their
// own edges (page_payload, terminal_text, telemetry, sparkplug_payload,
// pose_can_output, the metrics). No I/O here: the caller logs what it wants
// said (counter restarts: pipeline().unit(u).counter_restarts).
//
// Latency: for every joint-angle output the time from the kernel's receive
// stamp of the row that completed it (recv_*, CLOCK_REALTIME) to the moment
// the angle is stored here (published) is put into a histogram; a second one
// starts when the row reached the estimator (the estimator's own share,
// without the wake-up and queueing before the loop read the datagram). The
// clock is an argument (daemons pass the SystemClock, tests a ManualClock).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/daemon/clock.hpp"
#include "boomsense/live/estimate.hpp"
#include "boomsense/live/latency_histogram.hpp"
#include "boomsense/pipeline/pipeline.hpp"
#include "boomsense/protocol/recording.hpp"

namespace boomsense::live {

struct LiveSettings {
  double impact_memory_s = 30;  // impacts stay in the snapshot this long
  size_t max_impacts = 10;
};

class LiveEstimator {
 public:
  LiveEstimator(calibration_files::PipelineInputs inputs, const daemon::Clock& clock, LiveSettings settings = {});

  // One recorded row (arrival order) from server `server_index`.
  void push(size_t server_index, const protocol::RecordingRow& row);
  // A CAN reference sample (cabin clock, time order).
  void push_reference(const crane::JointReference& ref);
  // The client's measured minimum path delay of a unit (what it writes as
  // `# path` into the recording): the pipeline's clock alignment uses it.
  void set_path_delay(uint32_t serial, double min_delay_s) { pipe_.set_path_delay(serial, min_delay_s); }
  // Loss counts by server index (the client's sequence trackers).
  void set_losses(std::vector<uint64_t> lost_by_server) { lost_by_server_ = std::move(lost_by_server); }

  Snapshot snapshot();
  // The latest pose with its quality judged at `now_us` (realtime clock):
  // the estimator's extrapolation flags, joints whose units fell silent for
  // a second stale, q4 "reference" while the ECU's is recent. Cheap: no
  // snapshot (the CAN output asks at its own rate).
  PoseEstimate estimate_at(int64_t now_us) const;
  // Impacts detected since the last call (at most `capacity` are kept
  // between calls; older ones are dropped and counted). Only once
  // keep_impact_records() was called: nobody else pays for the queue.
  void keep_impact_records(size_t capacity) { record_capacity_ = capacity; }
  std::vector<ImpactEstimate> take_impact_records();
  uint64_t impact_records_dropped() const { return records_dropped_; }
  // Keep every unit's motion from now on (only the standard CAN messages pay for it).
  void keep_unit_motion();
  // The means since the last call for `unit` (1..6).
  UnitMotion take_unit_motion(int unit);
  const LatencyHistogram& latency() const { return latency_; }
  const LatencyHistogram& processing_latency() const { return processing_; }
  const pipeline::Pipeline& pipeline() const { return pipe_; }
  const JointSources& joint_sources() const { return sources_; }

  // Every joint-angle estimate as it is made (the grid's rate), for a
  // channel or a test that wants each one, not the latest.
  std::function<void(const PoseEstimate&)> on_estimate;

 private:
  PoseEstimate pose_of(const crane::JointState& q) const;
  ImpactEstimate impact_of(const pipeline::ImpactOutput& o) const;
  bool unit_silent(int unit, int64_t now_us) const;

  const daemon::Clock& clock_;
  LiveSettings settings_;
  bool pose_calibrated_, impacts_calibrated_;
  pipeline::Pipeline pipe_;
  JointSources sources_;
  std::vector<std::pair<uint32_t, int>> unit_by_serial_;
  std::array<int, pipeline::kUnits + 1> server_of_unit_{};
  std::array<std::deque<int64_t>, pipeline::kUnits + 1> recent_recv_us_;  // last second, per unit
  std::vector<uint64_t> lost_by_server_;
  int64_t current_recv_us_ = 0;
  int64_t current_read_us_ = 0;
  std::array<double, pipeline::kUnits + 1> first_offset_s_{};
  std::array<bool, pipeline::kUnits + 1> have_offset_{};
  PoseEstimate estimate_, reference_;
  double q4_m_;
  std::deque<ImpactEstimate> recent_impacts_;  // newest first
  std::vector<ImpactEstimate> records_;
  size_t record_capacity_ = 0;
  uint64_t records_dropped_ = 0;
  struct MotionSums {
    Eigen::Vector3d gyro = Eigen::Vector3d::Zero(), accel = Eigen::Vector3d::Zero();
    Eigen::Vector3d pending_gyro = Eigen::Vector3d::Zero(), pending_accel = Eigen::Vector3d::Zero();
    uint64_t n = 0;
    UnitMotion last;
  };
  std::array<MotionSums, pipeline::kUnits + 1> motion_{};
  LatencyHistogram latency_, processing_;
  uint64_t rows_ = 0, angle_outputs_ = 0, impacts_total_ = 0, reference_samples_ = 0, sequence_ = 0;
};

}  // namespace boomsense::live
