#include "boomsense/live/segment_sensors.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace boomsense::live {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kQuarterTurn = 3.14159265358979323846 / 2.0;  // the telescope across the outer boom (q2 + q3 + 90 deg)
}  // namespace

SegmentAxes segment_axes(const crane::Kinematics& kinematics, int unit) {
  if (unit < 2 || unit > 4)
    throw std::out_of_range("segment axes exist for the boom units 2..4, not " + std::to_string(unit));
  // Any joint state gives the same axes in the unit's frame; one where no
  // segment is vertical keeps the cross products well conditioned.
  crane::JointState q;
  q.q2_rad = 0.3;
  q.q3_rad = -1.4;
  q.q4_m = 2.0;
  const std::vector<Eigen::Vector3d> line = kinematics.centre_line(q);
  // centre_line: unit 1, tip (pivot), end of the elbow offset, elbow (O3), lift joint (O2), ...
  const Eigen::Vector3d forward_base =
      unit == 4 ? (line[3] - line[4]).normalized() : (line[1] - line[2]).normalized();
  const Eigen::Vector3d lift_axis_base = kinematics.tip_frames(q)[1].linear().col(2).normalized();
  Eigen::Vector3d right_base = lift_axis_base;
  // To the right looking forward: forward x z_base points right (x forward, z up -> -y).
  if (right_base.dot(forward_base.cross(Eigen::Vector3d::UnitZ())) < 0) right_base = -right_base;
  const Eigen::Vector3d up_base = right_base.cross(forward_base);
  const Eigen::Matrix3d r_unit_base = kinematics.unit_frame(unit, q).linear().transpose();
  return {r_unit_base * forward_base, r_unit_base * right_base, r_unit_base * up_base};
}

SegmentSensors::SegmentSensors(const crane::Kinematics& kinematics, std::vector<can::SlopeSensorConfig> sensors,
                               double max_age_s)
    : sensors_(std::move(sensors)), max_age_s_(max_age_s) {
  for (const auto& s : sensors_) axes_.push_back(segment_axes(kinematics, s.unit));
}

std::vector<SensorReadings> SegmentSensors::read(double now_s, const PoseEstimate& estimate,
                                                 const std::array<UnitMotion, 7>& motion) const {
  const JointQualities& q = estimate.quality;
  const bool q2_stale = q.q2 == JointQuality::kStale, q3_stale = q.q3 == JointQuality::kStale;
  const bool q2_out = q.q2 == JointQuality::kExtrapolated, q3_out = q.q3 == JointQuality::kExtrapolated;
  std::vector<SensorReadings> out;
  const bool estimate_fresh = estimate.valid && now_s - estimate.t_s <= max_age_s_;
  for (size_t i = 0; i < sensors_.size(); ++i) {
    const int unit = sensors_[i].unit;
    const SegmentAxes& ax = axes_[i];
    const UnitMotion& m = motion[static_cast<size_t>(unit)];
    SensorReadings r;
    r.unit_fresh = m.valid && now_s - m.t_s <= max_age_s_;
    const bool unit_stale = !m.valid || now_s - m.t_s > 1.0;
    // Pitch: the estimator's segment angle.
    if (estimate_fresh) {
      const bool main_boom = unit == 4;
      const double pitch_rad = main_boom ? estimate.q.q2_rad : estimate.q.q2_rad + estimate.q.q3_rad + kQuarterTurn;
      r.slope.pitch_deg = pitch_rad / kDeg;
      const bool stale = main_boom ? q2_stale : q2_stale || q3_stale;
      const bool extrapolated = main_boom ? q2_out : q2_out || q3_out;
      r.slope.pitch_fom = can::figure_of_merit(true, stale, extrapolated);
      r.slope.latency_s = now_s - estimate.t_s;
    } else {
      r.slope.latency_s = r.unit_fresh ? now_s - m.t_s : 0.0;
    }
    if (r.unit_fresh) {
      // Roll about the forward axis from the unit's gravity direction.
      r.slope.roll_deg = std::atan2(-m.up.dot(ax.right), m.up.dot(ax.up)) / kDeg;
      r.slope.roll_fom = can::figure_of_merit(true, unit_stale, false);
      const Eigen::Vector3d& w = m.gyro_radps;
      r.rate.pitch_degps = w.dot(ax.right) / kDeg;
      r.rate.roll_degps = w.dot(ax.forward) / kDeg;
      r.rate.yaw_degps = -w.dot(ax.up) / kDeg;
      r.rate.fom = can::figure_of_merit(true, unit_stale, false);
      r.rate.latency_s = now_s - m.t_s;
      const Eigen::Vector3d& f = m.accel_mps2;
      r.accel.lateral_mps2 = f.dot(ax.right);
      r.accel.longitudinal_mps2 = f.dot(ax.forward);
      r.accel.vertical_mps2 = f.dot(ax.up);
      r.accel.fom = can::figure_of_merit(true, unit_stale, false);
    }
    out.push_back(r);
  }
  return out;
}

}  // namespace boomsense::live
