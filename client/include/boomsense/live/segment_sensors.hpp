// The boom's units as standard slope sensors (issue 27, docs/can-output.md):
// what each sensor's SSI2, ARI and ACCS carry, from the live estimate and the
// unit's own motion. Pure: numbers in, readings out; time is an argument.
//
// Each sensor's axes are its boom segment's, fixed in the unit's frame by the
// DH chain (INTERFACES section 4; constant for any joint state, as the
// units ride their links):
//   forward (longitudinal): along the segment, away from the slew axis:
//     unit 4, the main boom, lift pin -> transfer pin (segment 2); units 3
//     and 2, the outer boom's telescope in the direction it extends (segment 3);
//   right (lateral): along the lift/transfer joint axis, to the right looking
//     forward (SAE J670: x forward, y right, z down);
//   up (vertical): right x forward, up in the boom's plane.
// Then:
//   pitch = the segment's angle in the boom's vertical plane from the
//     horizontal, positive up: q2 (unit 4), q2 + q3 + 90 deg (units 3, 2), the
//     angles INTERFACES section 5 gives a digital level; the estimator's,
//     which refers them to the slew column (eq. 8 cancels the chassis' lean):
//     a gravity-referenced reading on a level chassis;
//   roll = the segment's tilt about its forward axis, positive right side
//     down (SAE J670), from the unit's own gravity direction:
//     atan2(-up.right, up.up) (across the boom's plane the pose calibration
//     changes nothing, so the unit's mounting per Table 2 gives it);
//   rates: pitch = w.right (tip rising), roll = w.forward (right side going
//     down), yaw = -w.up (turning right); the unit's bias-corrected gyro,
//     averaged since the last message;
//   accelerations: the calibrated accelerometer (specific force, +g on the
//     vertical axis of a level segment at rest) on forward, right and up,
//     averaged since the last message.
// Figures of merit (can::figure_of_merit): pitch from the joints' quality in
// the estimate (stale when one of its units fell silent for a second: q2
// units 4, 5; q3 units 3, 4, 5; extrapolated: outside the calibration
// drive), roll, rates and accelerations from the sensor's own unit. Latency: the estimate's age (pitch and roll), the
// newest sample's (rates).
#pragma once

#include <Eigen/Core>

#include <array>
#include <vector>

#include "boomsense/can/pose_output.hpp"
#include "boomsense/can/standard_output.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/live/estimate.hpp"

namespace boomsense::live {

struct SegmentAxes {
  Eigen::Vector3d forward, right, up;  // unit vectors in the unit's frame
};
// Units 2, 3, 4. Throws std::out_of_range for another.
SegmentAxes segment_axes(const crane::Kinematics& kinematics, int unit);

struct SensorReadings {
  can::SlopeReading slope;
  can::RateReading rate;
  can::AccelerationReading accel;
  bool unit_fresh = false;  // the unit's newest sample is recent: the sensor may speak
};

class SegmentSensors {
 public:
  SegmentSensors(const crane::Kinematics& kinematics, std::vector<can::SlopeSensorConfig> sensors,
                 double max_age_s = 0.2);
  // One reading per sensor (in the configuration's order). `motion[u]` is
  // unit u's (index 1..6); `now_s` the cabin clock.
  std::vector<SensorReadings> read(double now_s, const PoseEstimate& estimate,
                                   const std::array<UnitMotion, 7>& motion) const;
  const std::vector<can::SlopeSensorConfig>& sensors() const { return sensors_; }

 private:
  std::vector<can::SlopeSensorConfig> sensors_;
  std::vector<SegmentAxes> axes_;
  double max_age_s_;
};

}  // namespace boomsense::live
