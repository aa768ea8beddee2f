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

std::unique_ptr<impacts::EventDetector> make_detector(DetectorKind kind, const impacts::BandDetectorParams& band,
                                                      const impacts::DesignDocumentDetectorParams& design_document) {
  if (kind == DetectorKind::kDesignDocument) return std::make_unique<impacts::DesignDocumentDetector>(design_document);
  return std::make_unique<impacts::BandDetector>(band);
}

attitude::Params crane_attitude_params() {
  attitude::Params p = attitude::improved_params();
  p.accel_lowpass_tau_s = 1.0;
  // The pipeline's gyros are temperature-calibrated (calib imu): what bias is
  // left is ~0.1 deg/s, not the 6 deg/s of BROAD's raw sensors. Starting the
  // bias states that uncertain makes the filter read the first seconds'
  // motion as bias (a 1.5 deg swing at start on crane-dev).
  p.initial_bias_var_radps2 = std::pow(0.5 * 3.14159265358979323846 / 180.0, 2);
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
      detector_(impact_cal_ ? make_detector(impact_cal_->detector, impact_cal_->band, impact_cal_->design_document_detector)
                            : make_detector(params.detector, params.band_detector, params.design_document_detector)),
      span2_(impact_cal_ ? impact_cal_->locator.span2_reference_s() : 0.0) {
  for (auto& u : units_) u.filter = attitude::DcmEkf(params_.attitude);
  for (int k = 2; k <= 5; ++k) axes_[static_cast<size_t>(k)] = pose::plane_axes(kinematics_, k);
  slew_axis_unit5_ = pose::slew_axis_in_unit5(kinematics_);
  if (pose_cal_) {
    // Each unit's gyro as the calibration drive measured it: its correction,
    // and the joint's axis in its frame for the in-plane angle.
    for (int k = 2; k <= 5; ++k) {
      const auto& g = pose_cal_->gyro[static_cast<size_t>(k)];
      if (!g) continue;
      gyro_correction_[static_cast<size_t>(k - 1)] = g->correction;
      if (g->joint_axis) axes_[static_cast<size_t>(k)] = pose::plane_axes_about(*g->joint_axis, axes_[static_cast<size_t>(k)]);
      if (k == 5 && g->slew_travel_rad > 0) slew_axis_unit5_ = g->slew_axis;
    }
  }
  angles_calibrated_ = pose_cal_ && pose_cal_->angles_fitted;
  q_current_.q4_m = params_.default_extension_m;
}

void Pipeline::JointRateTrack::update(double t_s, double rate_radps, double tau_s) {
  const double dt = t_s - t_last_s;
  if (started && dt > 0 && dt < 0.5) {
    const double alpha = dt / (tau_s + dt);
    const double prev = lp_radps;
    lp_radps += alpha * (rate_radps - lp_radps);
    accel_radps2 += alpha * ((lp_radps - prev) / dt - accel_radps2);
  } else {
    lp_radps = rate_radps;
    accel_radps2 = 0;
    started = true;
  }
  raw_radps = rate_radps;
  t_last_s = t_s;
}

const crane::JointState& Pipeline::compensation_pose() const {
  return q_current_;
}

void Pipeline::push_reference(const ReferenceSample& ref) {
  reference_ = ref;
  q_current_.q4_m = ref.q.q4_m;
  if (!angles_calibrated_) {  // calibration drive: the reference is the best pose we have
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
  const Eigen::Vector3d gyro = gyro_correction_[static_cast<size_t>(*unit_no - 1)] * to_eigen(cal.gyro_radps);
  const Eigen::Vector3d accel = to_eigen(cal.accel_mps2);
  if (on_unit_sample) on_unit_sample(*unit_no, t_s, accel, gyro);
  process_unit_sample(*unit_no, u, t_s, accel, gyro);
}

void Pipeline::process_unit_sample(int unit, Unit& u, double t_s, const Eigen::Vector3d& accel,
                                   const Eigen::Vector3d& gyro) {
  UnitState& st = u.state;
  Eigen::Vector3d accel_used = accel;
  // Joint rates from the gyros about the joints' axes (bias-corrected):
  // unit 5 turns with the slew, unit 4 with the lift, unit 3 with lift and
  // transfer (their axes are parallel, Table 1 alpha3 = 0).
  const Eigen::Vector3d w = gyro - u.filter.state().gyro_bias_radps;
  if (unit == 5) {
    const double rate = w.dot(slew_axis_unit5_);
    JointRateTrack& j = joint_rate_[0];
    if (j.started && t_s - j.t_last_s > 0 && t_s - j.t_last_s < 0.5) q1_rad_ += 0.5 * (rate + j.raw_radps) * (t_s - j.t_last_s);
    j.update(t_s, rate, params_.slew_rate_tau_s);
  } else if (unit == 4) {
    joint_rate_[1].update(t_s, w.dot(axes_[4].axis), params_.slew_rate_tau_s);
  } else if (unit == 3) {
    joint_rate_[2].update(t_s, w.dot(axes_[3].axis) - joint_rate_[1].lp_radps, params_.slew_rate_tau_s);
  }
  if ((params_.compensate_slew || params_.compensate_boom_motion) && unit >= 2 && unit <= 4 && joint_rate_[0].started) {
    // f = a + g up: remove the rigid-body acceleration the joints' motion gives the unit.
    pose::JointMotion m;
    for (size_t k = 0; k < 3; ++k) {
      const bool on = k == 0 ? params_.compensate_slew : params_.compensate_boom_motion;
      if (!on || !joint_rate_[k].started) continue;
      m.rate_radps[k] = joint_rate_[k].lp_radps;
      m.accel_radps2[k] = joint_rate_[k].accel_radps2;
    }
    accel_used -= pose::rigid_body_acceleration_in_unit(kinematics_, unit, compensation_pose(), m);
  }
  if (!u.filter_started) {
    // The filter's first update only initialises it (c3 from the
    // accelerometer): give it the mean of a still start.
    if (u.start_n == 0) u.start_t_s = t_s;
    const bool still = gyro.norm() < params_.filter_start_rate_radps;
    if (still && t_s - u.start_t_s < params_.filter_start_s) {
      u.start_accel_sum += accel_used;
      u.start_gyro_sum += gyro;
      ++u.start_n;
      return;
    }
    if (u.start_n > 0) {
      u.filter.update(u.start_t_s, u.start_gyro_sum / u.start_n, u.start_accel_sum / u.start_n);
      u.last_filter_t_s = u.start_t_s;
    }
    u.filter_started = true;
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
    impacts::UnitSample sample;
    sample.unit = unit;
    sample.t_s = t_s;
    sample.accel_mps2 = {accel.x(), accel.y(), accel.z()};
    sample.transient_mps2 = out.transient_accel_mps2.norm();
    detector_->push(sample);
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
    out.q1_rate_radps = joint_rate_[0].lp_radps;
    out.q1_rad = q1_rad_;
    if (angles_calibrated_ && have[3] && have[4] && have[5]) {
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

std::optional<double> Pipeline::span2_length_m() const {
  if (!reference_) return std::nullopt;
  return kinematics_.unit_arc_m(3, q_current_) - kinematics_.unit_arc_m(2, q_current_);
}

void Pipeline::handle_events() {
  auto& events = detector_->events();
  if (events.empty()) return;
  for (const auto& e : events) {
    if (on_impact_event) on_impact_event(e, span2_length_m());
    if (!impact_cal_) continue;
    ImpactOutput out;
    out.event = e;
    // Span 2's travel time follows the telescope: from the ECU's extension
    // when the calibration knew it too, else from the events that cross
    // span 2 (impacts::Span2Tracker).
    const auto& wave = impact_cal_->locator.wave();
    const auto length = span2_length_m();
    if (wave && length && wave->fit_result().span2_length_m > 0)
      out.span2_scale = *length / wave->fit_result().span2_length_m;
    else
      out.span2_scale = span2_.scale();
    out.location = impact_cal_->locator.locate(e, impacts::LocatorContext{out.span2_scale});
    if (auto t2 = impact_cal_->locator.span2_travel_observed(e, out.location)) span2_.observe(*t2);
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
    detector_->flush();
    handle_events();
  }
  emit_grid();
}

}  // namespace boomsense::pipeline
