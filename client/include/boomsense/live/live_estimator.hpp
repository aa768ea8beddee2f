// The client's online estimator (issue 9): every recorded row goes through
// the one estimator pipeline (estimator/pipeline) as it arrives; the latest
// joint angles, the CAN reference, per-unit status and recent impacts are
// kept as a Snapshot for the terminal view and the page.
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
#include <string>
#include <vector>

#include "boomsense/daemon/clock.hpp"
#include "boomsense/pipeline/calibration_files.hpp"
#include "boomsense/pipeline/pipeline.hpp"
#include "boomsense/protocol/recording.hpp"

namespace boomsense::live {

// Latency histogram: 10 us bins up to 100 ms (bounded memory, any run length).
class LatencyHistogram {
 public:
  void add_us(int64_t latency_us);
  uint64_t count() const { return count_; }
  // Upper edge of the bin holding the p-quantile (0 < p <= 1), microseconds.
  double quantile_us(double p) const;
  double max_us() const { return static_cast<double>(max_us_); }
  double sum_us() const { return static_cast<double>(sum_us_); }
  // Observations below `bound_us` (exact for a multiple of kBin_us up to
  // kBins * kBin_us; beyond that, the count of all up to the overflow bin).
  uint64_t count_below_us(int64_t bound_us) const;

  static constexpr int64_t kBin_us = 10;
  static constexpr size_t kBins = 10'000;

 private:
  std::array<uint64_t, kBins + 1> bins_{};  // last: overflow
  uint64_t count_ = 0;
  int64_t max_us_ = 0;
  int64_t sum_us_ = 0;
};

using Point2 = std::array<double, 2>;  // side view: radial distance, height (m)

struct AngleView {
  bool valid = false;
  double t_s = 0;
  double q1_deg = 0, q2_deg = 0, q3_deg = 0, q4_m = 0;
  double q1_rate_degps = 0;
  bool still = false;
  // Outside what the calibration drive showed (pose::check_envelope): an
  // extrapolation of the fit.
  bool q2_extrapolated = false, q3_extrapolated = false;
  std::vector<Point2> boom;  // centre line, unit 1 -> unit 6, in the boom's vertical plane
  std::array<double, 3> tool_m{};  // the tool pivot (frame 4 of Table 1) in the base frame, x y z
};

struct UnitView {
  int unit = 0;
  uint32_t serial = 0;
  bool seen = false;
  bool stale = true;  // no frame in the last second
  uint64_t frames = 0;
  double rate_hz = 0;  // frames in the last second
  uint64_t lost = 0;   // sequence gaps of the unit's server
  int server_index = -1;  // the client's server it arrives from (-1: not seen)
  uint64_t counter_restarts = 0;  // power cycles seen (pipeline::UnitState::counter_restarts)
  double temp_degC = 0;
  double clock_offset_s = 0;          // cabin - device (the device's power-on time on the cabin clock)
  double clock_offset_change_ms = 0;  // since the unit's first estimate
  double drift_ppm = 0;
  double path_delay_ms = 0;  // the path's measured minimum delay (0: unknown)
  bool at_rest = false;
};

struct ImpactView {
  double t_s = 0;
  double age_s = 0;
  int primary_unit = 0;
  int span = 0;
  double position = 0;
  double magnitude_mps2 = 0;
  Point2 at{};  // on the estimated boom's side view
};

// One impact as it was detected, for channels that deliver every event
// (MQTT): numbered from 1 in detection order.
struct ImpactRecord {
  uint64_t id = 0;
  double t_s = 0;  // the primary unit's onset, cabin clock
  int primary_unit = 0;
  int span = 0;
  double position = 0;
  std::array<double, 3> at_m{};  // on the estimated boom, base frame
  double magnitude_mps2 = 0;
  int units_detected = 0;  // units whose onset was found
  double fit_cost = 0;     // the locator's cost per detecting unit (1: one sigma)
};

// One unit's motion for the standard CAN messages (issue 27): the means of
// its bias-corrected gyro and calibrated accelerometer over the samples
// since the last take, in the unit's own frame, and its latest up vector
// (the attitude filter's gravity direction).
struct UnitMotion {
  bool valid = false;
  double t_s = 0;  // its newest sample, cabin clock
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  uint64_t samples = 0;  // in these means (0: no new sample: the previous means again)
};

struct Snapshot {
  double now_s = 0;       // cabin clock (UTC epoch seconds)
  uint64_t sequence = 0;  // snapshots taken so far
  AngleView estimate;
  AngleView reference;  // valid when a CAN reference is present
  std::vector<UnitView> units;
  std::vector<ImpactView> impacts;  // newest first
  uint64_t rows = 0, angle_outputs = 0, impacts_total = 0, reference_samples = 0;
  uint64_t unknown_serial = 0;
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  double processing_p99_ms = 0;
  uint64_t latency_count = 0;
  bool pose_calibrated = false;
  bool impacts_calibrated = false;
};

struct LiveSettings {
  double impact_memory_s = 30;  // impacts stay on the drawing this long
  size_t max_impacts = 10;
};

class LiveEstimator {
 public:
  LiveEstimator(pipeline::PipelineInputs inputs, const daemon::Clock& clock, LiveSettings settings = {});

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
  // The latest joint-angle estimate (cheap: no snapshot).
  const AngleView& estimate() const { return estimate_; }
  // Impacts detected since the last call (at most `capacity` are kept
  // between calls; older ones are dropped and counted). Only once
  // keep_impact_records() was called: nobody else pays for the queue.
  void keep_impact_records(size_t capacity) { record_capacity_ = capacity; }
  std::vector<ImpactRecord> take_impact_records();
  uint64_t impact_records_dropped() const { return records_dropped_; }
  // Keep every unit's motion from now on (only the standard CAN messages pay for it).
  void keep_unit_motion();
  // The means since the last call for `unit` (1..6).
  UnitMotion take_unit_motion(int unit);
  const LatencyHistogram& latency() const { return latency_; }
  const LatencyHistogram& processing_latency() const { return processing_; }
  const pipeline::Pipeline& pipeline() const { return pipe_; }

 private:
  AngleView side_view(const crane::JointState& q) const;

  const daemon::Clock& clock_;
  LiveSettings settings_;
  bool pose_calibrated_, impacts_calibrated_;
  pipeline::Pipeline pipe_;
  std::vector<std::pair<uint32_t, int>> unit_by_serial_;
  std::array<int, pipeline::kUnits + 1> server_of_unit_{};
  std::array<std::deque<int64_t>, pipeline::kUnits + 1> recent_recv_us_;  // last second, per unit
  std::vector<uint64_t> lost_by_server_;
  int64_t current_recv_us_ = 0;
  int64_t current_read_us_ = 0;
  std::array<double, pipeline::kUnits + 1> first_offset_s_{};
  std::array<uint64_t, pipeline::kUnits + 1> restarts_logged_{};  // counter restarts already said on stderr
  std::array<bool, pipeline::kUnits + 1> have_offset_{};
  AngleView estimate_, reference_;
  double q4_m_;
  std::deque<pipeline::ImpactOutput> impacts_;
  std::vector<ImpactRecord> records_;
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

// The snapshot as one JSON object (the page's SSE `data:`).
std::string to_json(const Snapshot& s);

// The terminal view: lines without ANSI codes (the caller redraws them).
std::vector<std::string> render_terminal(const Snapshot& s);

}  // namespace boomsense::live
