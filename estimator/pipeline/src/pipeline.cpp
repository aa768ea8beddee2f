#include "boomsense/pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "boomsense/protocol/frame.hpp"

namespace boomsense::pipeline {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d to_eigen(const calibration::Vec3& v) { return {v[0], v[1], v[2]}; }

}  // namespace

attitude::Params crane_attitude_params() {
  attitude::Params p = attitude::improved_params();
  p.accel_lowpass_tau_s = 1.0;
  return p;
}

Pipeline::Pipeline(crane::CraneConfig crane, calibration::CalibrationSet imu_cal,
                   std::optional<pose::PoseCalibration> pose_cal, std::optional<ImpactCalibration> impact_cal,
                   PipelineParams params)
    : crane_(std::move(crane)),
      kinematics_(crane_.geometry),
      imu_cal_(std::move(imu_cal)),
      pose_cal_(std::move(pose_cal)),
      impact_cal_(std::move(impact_cal)),
      params_(params),
      detector_(impact_cal_ ? impact_cal_->detector : impacts::DetectorParams{}) {
  for (auto& u : units_) u.filter = attitude::DcmEkf(params_.attitude);
  for (int k = 2; k <= 5; ++k) axes_[static_cast<size_t>(k)] = pose::plane_axes(kinematics_, k);
  slew_axis_unit5_ = pose::slew_axis_in_unit5(kinematics_);
  q_current_.q4_m = params_.default_extension_m;
}

const crane::JointState& Pipeline::compensation_pose() const {
  return q_current_;
}

void Pipeline::push_reference(const crane::JointReference& ref) {
  q_current_.q4_m = ref.q.q4_m;
  if (!pose_cal_) {  // calibration drive: the reference is the best pose we have
    q_current_.q2_rad = ref.q.q2_rad;
    q_current_.q3_rad = ref.q.q3_rad;
  }
}

void Pipeline::push(const protocol::RecordingRow& row) {
  ++stats_.rows;
  const auto unit_no = crane_.unit_of_serial(row.frame.serial);
  if (!unit_no) {
    ++stats_.unknown_serial;
    return;
  }
  Unit& u = units_[static_cast<size_t>(*unit_no - 1)];
  const int64_t device_us = u.unwrap.unwrap(row.frame.device_us, row.recv_time_us);
  if (u.last_device_us != INT64_MIN && device_us <= u.last_device_us) {
    // A frame received twice, or out of order: the filters need time order.
    if (device_us == u.last_device_us) ++stats_.duplicates;
    else ++stats_.out_of_order;
    return;
  }
  u.last_device_us = device_us;
  const int64_t t_us = u.clock.push(row.frame.device_us, row.recv_time_us);
  const double t_s = static_cast<double>(t_us) * 1e-6;

  // Temperature: causal smoothing (the zero-delay filter needs the future).
  const double temp_raw_degC = protocol::temp_raw_to_degC(row.frame.temp_raw);
  const double temp_degC = u.temp.update(t_s, temp_raw_degC);
  const calibration::CalibratedSample cal = imu_cal_.apply(row, temp_degC);

  UnitState& st = u.state;
  st.serial = row.frame.serial;
  ++st.frames;
  st.last_recv_us = row.recv_time_us;
  st.temp_degC = temp_degC;
  st.clock_offset_s = static_cast<double>(t_us - device_us) * 1e-6;
  st.clock_drift_ppm = u.clock.estimate().drift_ppm;
  st.seen = true;
  process_unit_sample(*unit_no, u, t_s, to_eigen(cal.accel_mps2), to_eigen(cal.gyro_radps));
}

void Pipeline::process_unit_sample(int unit, Unit& u, double t_s, const Eigen::Vector3d& accel,
                                   const Eigen::Vector3d& gyro) {
  UnitState& st = u.state;
  Eigen::Vector3d accel_used = accel;
  if (unit == 5) {
    // Slew rate: unit 5 turns with the slew column; its bias-corrected gyro
    // about the slew axis (plus the tractor's negligible yaw).
    const double rate = (gyro - u.filter.state().gyro_bias_radps).dot(slew_axis_unit5_);
    if (q1_started_) {
      const double dt = t_s - t5_last_s_;
      if (dt > 0 && dt < 0.5) {
        const double alpha = dt / (params_.slew_rate_tau_s + dt);
        const double lp_prev = q1_rate_lp_radps_;
        q1_rate_lp_radps_ += alpha * (rate - q1_rate_lp_radps_);
        q1_accel_radps2_ = (q1_rate_lp_radps_ - lp_prev) / dt;
        q1_rad_ += 0.5 * (rate + q1_rate_radps_) * dt;
      }
    } else {
      q1_rate_lp_radps_ = rate;
      q1_started_ = true;
    }
    q1_rate_radps_ = rate;
    t5_last_s_ = t_s;
  }
  if (params_.compensate_slew && unit >= 2 && unit <= 4 && q1_started_) {
    // f = a + g up: remove the slew's share of a (centripetal + tangential).
    accel_used -= pose::slew_acceleration_in_unit(kinematics_, unit, compensation_pose(), q1_rate_lp_radps_,
                                                  q1_accel_radps2_);
  }
  const attitude::Output out = u.filter.update(t_s, gyro, accel_used);
  if (out.status == attitude::Status::kRejectedNonFinite || out.status == attitude::Status::kRejectedTime) return;
  // Stillness, independent of the filter variant: the larger of rate and
  // transient (each relative to its limit), low-passed; still below 1.
  const double motion = std::max((gyro - out.gyro_bias_radps).norm() / params_.still_rate_radps,
                                 out.transient_accel_mps2.norm() / params_.still_transient_mps2);
  const double dt_f = u.last_filter_t_s > 0 ? t_s - u.last_filter_t_s : 0.0;
  u.last_filter_t_s = t_s;
  const double a_lp = std::clamp(dt_f / params_.still_tau_s, 0.0, 1.0);
  u.motion_lp = dt_f > 0 ? u.motion_lp + a_lp * (motion - u.motion_lp) : motion;
  st.last_t_s = t_s;
  st.up = out.up;
  st.transient_mps2 = out.transient_accel_mps2;
  st.at_rest = u.motion_lp < 1.0;
  newest_s_ = std::max(newest_s_, t_s);
  if (on_attitude) on_attitude(unit, t_s, out);

  if (unit >= 2 && unit <= 5) {
    u.gammas.push_back({t_s, pose::gravity_angle(axes_[static_cast<size_t>(unit)], out.up), st.at_rest});
    while (u.gammas.size() > 2 && u.gammas.front().t_s < t_s - 1.0) u.gammas.pop_front();
  }
  if (params_.detect_impacts) {
    detector_.push(unit, t_s, out.transient_accel_mps2.norm());
    handle_events();
  }
  emit_grid();
}

bool Pipeline::gamma_at(int unit, double t_s, double& gamma, bool& at_rest) const {
  const auto& g = units_[static_cast<size_t>(unit - 1)].gammas;
  if (g.empty() || t_s < g.front().t_s || t_s > g.back().t_s) return false;
  // The newest samples are the likely ones: search from the back.
  size_t i = g.size() - 1;
  while (i > 0 && g[i - 1].t_s > t_s) --i;
  if (i == 0) {
    gamma = g[0].gamma_rad;
    at_rest = g[0].at_rest;
    return true;
  }
  const GammaPoint& a = g[i - 1];
  const GammaPoint& b = g[i];
  const double w = b.t_s > a.t_s ? (t_s - a.t_s) / (b.t_s - a.t_s) : 0.0;
  gamma = a.gamma_rad + w * pose::wrap_angle(b.gamma_rad - a.gamma_rad);
  at_rest = a.at_rest && b.at_rest;
  return true;
}

void Pipeline::emit_grid() {
  // Watermark: the oldest "latest time" among the units the angles need,
  // ignoring units that lag by more than max_unit_lag_s (dropped out).
  double watermark = std::numeric_limits<double>::infinity();
  int contributing = 0;
  for (int k = 2; k <= 5; ++k) {
    const Unit& u = units_[static_cast<size_t>(k - 1)];
    if (u.gammas.empty() || u.gammas.back().t_s < newest_s_ - params_.max_unit_lag_s) continue;
    watermark = std::min(watermark, u.gammas.back().t_s);
    ++contributing;
  }
  if (contributing == 0) return;
  if (!grid_started_) {
    next_grid_s_ = std::ceil(watermark / params_.output_period_s) * params_.output_period_s;
    grid_started_ = true;
  }
  while (next_grid_s_ <= watermark) {
    AngleOutput out;
    out.t_s = next_grid_s_;
    std::array<bool, 7> have{};
    bool still = true;
    for (int k = 2; k <= 5; ++k) {
      bool rest = false;
      have[static_cast<size_t>(k)] = gamma_at(k, next_grid_s_, out.gamma_rad[static_cast<size_t>(k)], rest);
      if (k >= 3) still = still && rest && have[static_cast<size_t>(k)];
    }
    out.still = still;
    out.q1_rate_radps = q1_rate_lp_radps_;
    out.q1_rad = q1_rad_;
    if (pose_cal_ && have[3] && have[4] && have[5]) {
      const pose::JointAngles q = pose::estimate_joint_angles(
          *pose_cal_, out.gamma_rad[3], out.gamma_rad[4], out.gamma_rad[5],
          have[2] ? std::optional<double>(out.gamma_rad[2]) : std::nullopt);
      out.q2_rad = q.q2_rad;
      out.q3_rad = q.q3_rad;
      q_current_.q2_rad = q.q2_rad;
      q_current_.q3_rad = q.q3_rad;
    } else {
      out.q2_rad = out.q3_rad = kNaN;
    }
    q_current_.q1_rad = q1_rad_;
    ++stats_.angles;
    if (on_angles) on_angles(out);
    next_grid_s_ += params_.output_period_s;
  }
}

void Pipeline::handle_events() {
  auto& events = detector_.events();
  if (events.empty()) return;
  for (const auto& e : events) {
    ImpactOutput out;
    out.event = e;
    for (int k = 1; k <= kUnits; ++k)
      out.arc.unit_arc_m[static_cast<size_t>(k - 1)] = kinematics_.unit_arc_m(k, q_current_);
    if (on_impact_event) on_impact_event(e, out.arc);
    if (!impact_cal_) continue;
    out.location = impact_cal_->wave.locate(e, out.arc);
    if (impact_cal_->design_document) out.design_document = impact_cal_->design_document->locate(e);
    if (impact_cal_->method == "design-document" && impact_cal_->design_document) out.location = out.design_document;
    if (!out.location.located) {
      ++stats_.rejected_impacts;
      continue;
    }
    ++stats_.impacts;
    if (on_impact) on_impact(out);
  }
  events.clear();
}

void Pipeline::finish() {
  if (params_.detect_impacts) {
    detector_.flush();
    handle_events();
  }
  emit_grid();
}

}  // namespace boomsense::pipeline
