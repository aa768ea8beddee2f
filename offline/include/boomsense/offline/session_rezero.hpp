// `replay --levels`: this session's digital-level readings re-zero the joint
// angles (docs/pose.md, "A level check per session").
//
// An accelerometer's zero-g bias moves between power-ons (crane-dev: 10
// mm/s^2 RMS per unit; docs/calibration.md), and a calibration cannot carry
// that: across gravity it is a tilt of bias / g, up to 0.1 deg, and nothing
// in a session without a reference shows it (docs/performance.md). A level
// read on segments 2 and 3 at a rest of this session gives the reference:
// each segment's reading, taken as the calibration's readings were
// (pose.json "level", from calib pose --levels or --can with --levels:
// against gravity the column's tilt comes off), less the estimate there and
// the calibration's own offset, is the change of beta2 (segment 2: q2) and
// beta3 (segment 3: q2 + q3 + 90 deg) for the whole session.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "boomsense/offline/csv_files.hpp"
#include "boomsense/pose/joint_angles.hpp"

namespace boomsense::offline {

// One joint-angle output of the first pass (pipeline::AngleOutput's fields that matter).
struct RezeroSample {
  double t_s = 0;
  double q2_rad = 0, q3_rad = 0;
  double q1_rate_radps = 0, q2_rate_radps = 0, q3_rate_radps = 0;
  double gamma5_rad = 0;
  bool gamma5_valid = false;
};

struct RezeroParams {
  double window_s = 0.5;              // the estimate at a reading: its median over +-window_s
  size_t min_outputs = 20;            // of them at least this many (a gap in the recording otherwise)
  double still_joint_radps = 0.0052;  // 0.3 deg/s: lift and transfer at rest (calib pose's threshold)
  double still_slew_radps = 0.0175;   // 1 deg/s
  double outlier_rad = 0.0052;  // 0.3 deg: with 3 or more readings, farther from their median (and 4 MADs) is dropped
};

struct SessionRezero {
  double beta2_change_rad = 0;  // added to beta2 (q2)
  double beta3_change_rad = 0;  // added to beta3 (q2 + q3)
  size_t used[2] = {0, 0};      // readings used of segments 2 and 3
  std::vector<double> kept_rad[2];  // each used reading less the estimate (before the reference's offset)
  // "NAME:LINE: why: dropped", one per reading not used.
  std::vector<std::string> dropped;
};

// Throws std::runtime_error naming `levels_name` when a segment keeps no
// reading (none, or all at moving times or outside the recording): the
// session cannot be re-zeroed from it.
SessionRezero rezero_from_levels(const std::vector<RezeroSample>& run, const std::vector<LevelReading>& readings,
                                 const pose::PoseCalibration::LevelReference& reference, const std::string& levels_name,
                                 const RezeroParams& params = {});

// calib pose --can with --levels: how the drive's readings relate to the
// ECU calibration's estimate `run` (a pass with it over the drive): against
// gravity (unit 5's gravity angle in the boom's plane added, the column's
// constant in the offsets) or against the column, whichever leaves the
// readings less spread about their median, and each segment's offset.
// `why` says which and by how much, `dropped` the readings not used (as
// SessionRezero::dropped). Throws as rezero_from_levels does.
pose::PoseCalibration::LevelReference level_reference_from_drive(const std::vector<RezeroSample>& run,
                                                                 const std::vector<LevelReading>& readings,
                                                                 const std::string& levels_name, std::string& why,
                                                                 std::vector<std::string>& dropped,
                                                                 const RezeroParams& params = {});

// The calibration with the change applied to every beta it holds (the
// model's too, and unit 2's beta3, which sees the same angle as unit 3).
pose::PoseCalibration rezeroed(pose::PoseCalibration cal, const SessionRezero& change);

}  // namespace boomsense::offline
