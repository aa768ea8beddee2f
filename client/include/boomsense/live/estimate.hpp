// The live estimator's output contract (issue 25, item 1): everything a
// channel shows (terminal, page, MQTT, Sparkplug, CAN output, metrics), in
// SI units and base-frame coordinates (Table 1's frame 0: x forward at
// q1 = 0, z up), as the estimator made it. Each channel formats it at its
// own edge (degrees, milliseconds, a side view) and nothing converts back.
// Plain values: no I/O, no clock.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string_view>
#include <vector>

#include "boomsense/crane/kinematics.hpp"

namespace boomsense::live {

// How far a joint's value can be trusted. One word per joint: stale wins
// over extrapolated (a joint whose units fell silent is not worth its
// envelope flag).
enum class JointQuality : uint8_t {
  kOk,            // q2, q3: from fresh units, inside what the calibration drive showed
  kExtrapolated,  // q2, q3: outside the drive's poses or slew rates (pose::check_envelope)
  kStale,         // a unit the joint is computed from sent nothing for a second
  kRelative,      // q1: the slew gyro integrated since the client started (drifts slowly)
  kReference,     // q4: the ECU's value, received within the last second
  kAssumed,       // q4: the calibration's default extension (no ECU on the bus)
};
// "ok", "extrapolated", "stale", "relative", "reference", "assumed".
constexpr std::string_view to_string(JointQuality q) {
  switch (q) {
    case JointQuality::kOk:
      return "ok";
    case JointQuality::kExtrapolated:
      return "extrapolated";
    case JointQuality::kStale:
      return "stale";
    case JointQuality::kRelative:
      return "relative";
    case JointQuality::kReference:
      return "reference";
    case JointQuality::kAssumed:
      return "assumed";
  }
  return "unknown";
}

struct JointQualities {
  JointQuality q1 = JointQuality::kRelative;
  JointQuality q2 = JointQuality::kOk;
  JointQuality q3 = JointQuality::kOk;
  JointQuality q4 = JointQuality::kAssumed;
};

// Which units each joint is computed from (design document eqs. 5 and 6,
// crane::CraneTopology): a joint is stale when one of them fell silent.
struct JointSources {
  std::vector<int> q1{5};        // the slew unit's gyro, integrated
  std::vector<int> q2{4, 5};     // eq. 5
  std::vector<int> q3{3, 4, 5};  // eq. 6 (unit 2 averaged in when it streams)
};

// A pose: the estimator's, or the ECU's reference (then the quality says
// "reference" for every joint it measures).
struct PoseEstimate {
  bool valid = false;
  double t_s = 0;  // cabin clock (UTC epoch seconds)
  crane::JointState q;      // rad, rad, rad, m
  double q1_rate_radps = 0;  // the slew rate, from the slew unit's gyro
  bool still = false;        // the topology's still units at rest
  JointQualities quality;
  Eigen::Vector3d tool_m = Eigen::Vector3d::Zero();  // the tool pivot (frame 4 of Table 1), base frame
  std::vector<Eigen::Vector3d> centre_line_m;        // unit 1 -> unit 6 (Kinematics::centre_line), base frame
};

// One impact as it was detected, numbered from 1 in detection order.
struct ImpactEstimate {
  uint64_t id = 0;
  double t_s = 0;  // the primary unit's onset, cabin clock
  int primary_unit = 0;
  int span = 0;
  double position = 0;  // along the span, 0..1
  // On the boom as the pipeline held it when the impact came out (its pose
  // then: 0.1-0.3 s after t_s, the detector's window and the grid's wait),
  // base frame; and that pose's slew: the boom's vertical plane then.
  Eigen::Vector3d at_m = Eigen::Vector3d::Zero();
  double slew_rad = 0;
  double magnitude_mps2 = 0;
  int units_detected = 0;  // units whose onset was found
  double fit_cost = 0;     // the locator's cost per detecting unit (1: one sigma)
};

// One unit's status.
struct UnitStatus {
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
  double clock_offset_s = 0;         // cabin - device (the device's power-on time on the cabin clock)
  double clock_offset_change_s = 0;  // since the unit's first estimate
  double drift_ppm = 0;
  double path_delay_s = 0;  // the path's measured minimum delay (0: unknown)
  bool at_rest = false;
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

// Quantiles of the latency histograms, seconds.
struct LatencySummary {
  uint64_t count = 0;
  double p50_s = 0, p99_s = 0, max_s = 0;
  double processing_p99_s = 0;  // from the row's arrival at the estimator
};

struct Snapshot {
  double now_s = 0;       // cabin clock (UTC epoch seconds)
  uint64_t sequence = 0;  // snapshots taken so far
  PoseEstimate estimate;
  PoseEstimate reference;  // valid when a CAN reference is present
  std::vector<UnitStatus> units;
  std::vector<ImpactEstimate> impacts;  // of the last impact_memory_s, newest first
  double impact_memory_s = 30;
  uint64_t rows = 0, angle_outputs = 0, impacts_total = 0, reference_samples = 0;
  uint64_t unknown_serial = 0;
  LatencySummary latency;
  bool pose_calibrated = false;
  bool impacts_calibrated = false;
};

}  // namespace boomsense::live
