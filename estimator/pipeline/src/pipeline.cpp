#include "boomsense/pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace boomsense::pipeline {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool in_range(int unit) { return unit >= 1 && unit <= kUnits; }

std::variant<impacts::BandDetector, impacts::DesignDocumentDetector> make_detector(
    DetectorKind kind, const impacts::BandDetectorParams& band,
    const impacts::DesignDocumentDetectorParams& design_document) {
  if (kind == DetectorKind::kDesignDocument) return impacts::DesignDocumentDetector(design_document);
  return impacts::BandDetector(band);
}

}  // namespace

attitude::Params crane_attitude_params() {
  attitude::Params p = attitude::improved_params();
  p.accel_lowpass_tau_s = 1.0;
  // The pipeline's gyros are temperature-calibrated (calib imu): what bias is
  // left is ~0.1 deg/s, not the 6 deg/s of BROAD's raw sensors. Starting the
  // bias states that uncertain made the filter read the first seconds'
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
      slew_({params_.joint_rate_tau_s, params_.attitude.max_gap_s}),
      lift_({params_.joint_rate_tau_s, params_.attitude.max_gap_s}),
      transfer_({params_.joint_rate_tau_s, params_.attitude.max_gap_s}),
      grid_(params_.grid),
      detector_(
          make_detector(impact_cal_ ? impact_cal_->detector : params_.detector,
                              impact_cal_ ? impact_cal_->band : params_.band_detector,
                              impact_cal_ ? impact_cal_->design_document_detector : params_.design_document_detector)),
      span2_(impact_cal_ ? impact_cal_->locator.span2_reference_s() : 0.0) {
  const crane::CraneTopology& topo = crane::kTopology;
  for (int k = 1; k <= kUnits; ++k) {
    Unit& u = units_[static_cast<size_t>(k - 1)];
    // A gyro without a temperature calibration keeps the filter's own
    // (BROAD's) bias prior: its raw bias is several deg/s, not the 0.1 deg/s
    // a calibrated one leaves (crane_attitude_params).
    attitude::Params ap = params_.attitude;
    const auto serial = crane_.serial_by_unit.find(k);
    if (serial == crane_.serial_by_unit.end() || imu_cal_.find(serial->second) == nullptr)
      ap.initial_bias_var_radps2 = std::max(ap.initial_bias_var_radps2, attitude::Params{}.initial_bias_var_radps2);
    u.filter = attitude::DcmEkf(ap);
    u.stillness = StillnessDetector(params_.still);
  }
  std::array<UnitFrontEndParams, kUnits> front{};
  const auto unit = [this](int k) -> Unit& { return units_[static_cast<size_t>(k - 1)]; };
  unit(topo.slew_unit).slew = true;
  for (int k : topo.boom_units) unit(k).boom = true;
  for (int k : topo.angle_units) {
    unit(k).angle = true;
    unit(k).axes = pose::plane_axes(kinematics_, k);
  }
  for (int k : topo.required_angle_units) unit(k).required = true;
  for (int k : topo.still_units) unit(k).still = true;
  slew_axis_ = pose::slew_axis_in_unit5(kinematics_);
  if (pose_cal_) {
    // Each unit's gyro as the calibration drive measured it: its correction,
    // and the joint's axis in its frame for the in-plane angle.
    for (int k = 2; k <= 5; ++k) {
      const auto& g = pose_cal_->gyro[static_cast<size_t>(k)];
      if (!g) continue;
      front[static_cast<size_t>(k - 1)].gyro_correction = g->correction;
      if (g->joint_axis && unit(k).angle) unit(k).axes = pose::plane_axes_about(*g->joint_axis, unit(k).axes);
      if (k == topo.slew_unit && g->slew_travel_rad > 0) slew_axis_ = g->slew_axis;
    }
    for (int k = 2; k <= 5; ++k) {
      Unit& u = unit(k);
      front[static_cast<size_t>(k - 1)].accel_correction = pose_cal_->accel[static_cast<size_t>(k)];
      // The clamp's offset (calib pose): in the unit's joint plane and along
      // the joint's axis, in its frame.
      if (pose_cal_->model) {
        const Eigen::Vector3d& p = pose_cal_->model->offset_m[static_cast<size_t>(k)];
        u.position_offset_m = p.x() * u.axes.e1 + p.y() * u.axes.e2 + p.z() * u.axes.axis;
      }
    }
  }
  for (size_t i = 0; i < kUnits; ++i) units_[i].front = UnitFrontEnd(front[i]);
  angles_calibrated_ = pose_cal_ && pose_cal_->angles_fitted;
  q_current_.q4_m = params_.default_extension_m;
}

void Pipeline::push_reference(const crane::JointReference& ref) {
  q_current_.q4_m = ref.q.q4_m;
  have_reference_ = true;
  if (!angles_calibrated_) {  // calibration drive: the reference is the best pose we have
    q_current_.q2_rad = ref.q.q2_rad;
    q_current_.q3_rad = ref.q.q3_rad;
  }
}

void Pipeline::set_path_delay(uint32_t serial, double min_delay_s) {
  const auto unit_no = crane_.unit_of_serial(serial);
  if (!unit_no || !in_range(*unit_no)) return;
  units_[static_cast<size_t>(*unit_no - 1)].front.set_path_delay(min_delay_s);
}

void Pipeline::push(const protocol::RecordingRow& row) {
  ++stats_.rows;
  const auto unit_no = crane_.unit_of_serial(row.frame.serial);
  if (!unit_no || !in_range(*unit_no)) {
    ++stats_.unknown_serial;
    return;
  }
  Unit& u = units_[static_cast<size_t>(*unit_no - 1)];
  const IntakeResult in = u.front.push(row, imu_cal_);
  if (in.restarted) ++stats_.counter_restarts;
  switch (in.intake) {
    case Intake::kDuplicate: ++stats_.duplicates; return;
    case Intake::kOutOfOrder: ++stats_.out_of_order; return;
    case Intake::kRejectedTime: ++stats_.rejected_time; return;
    case Intake::kSample: break;
  }
  u.attitude.seen = true;
  if (on_unit_sample) on_unit_sample(*unit_no, in.t_s, in.accel_mps2, in.gyro_radps);
  process_unit_sample(*unit_no, u, in.t_s, in.accel_mps2, in.gyro_radps);
}

void Pipeline::process_unit_sample(int unit, Unit& u, double t_s, const Eigen::Vector3d& accel,
                                   const Eigen::Vector3d& gyro) {
  UnitAttitudeStatus& st = u.attitude;
  Eigen::Vector3d accel_used = accel;
  // The joints' rates from the gyros about their axes (bias-corrected): the
  // slew unit turns with the slew column, unit 4 with the lift, unit 3 with
  // lift and transfer (parallel axes, Table 1 alpha3 = 0).
  const Eigen::Vector3d w = gyro - u.filter.state().gyro_bias_radps;
  if (u.slew) slew_.update(t_s, w.dot(slew_axis_));
  if (unit == 4 && u.angle) lift_.update(t_s, w.dot(u.axes.axis));
  if (unit == 3 && u.angle) transfer_.update(t_s, w.dot(u.axes.axis) - lift_.rate_lp_radps());
  // A unit on the boom, or the slew unit off the slew axis (its clamp sits
  // on the column's surface, not on its centre line).
  const bool rides = u.boom || (u.slew && !u.position_offset_m.isZero());
  if ((params_.compensate_slew || params_.compensate_boom_motion) && rides && slew_.started()) {
    // f = a + g up: remove the rigid-body acceleration the joints' motion
    // gives the unit (pose::rigid_body_acceleration_in_unit).
    pose::JointMotion m;
    const std::array<const JointRateEstimator*, 3> joints{&slew_, &lift_, &transfer_};
    for (size_t k = 0; k < 3; ++k) {
      const bool on = k == 0 ? params_.compensate_slew : params_.compensate_boom_motion;
      if (!on || !joints[k]->started()) continue;
      m.rate_radps[k] = joints[k]->rate_lp_radps();
      m.accel_radps2[k] = joints[k]->accel_radps2();
    }
    accel_used -= pose::rigid_body_acceleration_in_unit(kinematics_, unit, q_current_, m, u.position_offset_m);
  }
  FilterStart& start = u.start;
  if (!start.started) {
    // The filter's first update only initialises it (c3 from the
    // accelerometer): give it the mean of a still start.
    if (start.n == 0) start.t_s = t_s;
    const bool still = gyro.norm() < params_.filter_start_rate_radps;
    if (still && t_s - start.t_s < params_.filter_start_s) {
      start.accel_sum += accel_used;
      start.gyro_sum += gyro;
      ++start.n;
      return;
    }
    if (start.n > 0) u.filter.update(start.t_s, start.gyro_sum / start.n, start.accel_sum / start.n);
    start.started = true;
  }
  const attitude::Output out = u.filter.update(t_s, gyro, accel_used);
  if (out.status == attitude::Status::kRejectedTime) {
    ++stats_.rejected_time;
    return;
  }
  if (out.status == attitude::Status::kRejectedNonFinite) {
    ++stats_.rejected_non_finite;
    return;
  }
  st.at_rest = u.stillness.update(t_s, (gyro - out.gyro_bias_radps).norm(), out.transient_accel_mps2.norm());
  st.last_t_s = t_s;
  st.up = out.up;
  st.transient_mps2 = out.transient_accel_mps2;
  newest_s_ = std::max(newest_s_, t_s);
  if (on_attitude) on_attitude(unit, t_s, out);

  if (u.angle) {
    u.gammas.push_back({t_s, pose::gravity_angle(u.axes, out.up), st.at_rest});
    while (u.gammas.size() > 2 && u.gammas.front().t_s < t_s - params_.gamma_history_s) u.gammas.pop_front();
  }
  if (params_.detect_impacts) {
    impacts::UnitSample sample;
    sample.unit = unit;
    sample.t_s = t_s;
    sample.accel_mps2 = {accel.x(), accel.y(), accel.z()};
    sample.transient_mps2 = out.transient_accel_mps2.norm();
    detector().push(sample);
    handle_events();
  }
  emit_grid();
}

bool Pipeline::gamma_at(const Unit& u, double t_s, double& gamma, bool& at_rest) const {
  const auto& g = u.gammas;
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
  std::array<std::optional<double>, kUnits> latest{};
  size_t n = 0;
  for (const Unit& u : units_) {
    if (!u.angle) continue;
    if (!u.gammas.empty()) latest[n] = u.gammas.back().t_s;
    ++n;
  }
  const auto watermark = grid_.watermark(std::span(latest.data(), n), newest_s_);
  if (!watermark) return;
  grid_.advance(*watermark, [this](double t_s) { emit_angles(t_s); });
}

void Pipeline::emit_angles(double t_s) {
  AngleOutput out;
  out.t_s = t_s;
  std::array<bool, kUnits + 1> have{};
  bool still = true, complete = true;
  for (int k = 1; k <= kUnits; ++k) {
    const Unit& u = units_[static_cast<size_t>(k - 1)];
    if (!u.angle) continue;
    bool rest = false;
    have[static_cast<size_t>(k)] = gamma_at(u, t_s, out.gamma_rad[static_cast<size_t>(k)], rest);
    out.gamma_valid[static_cast<size_t>(k)] = have[static_cast<size_t>(k)];
    if (u.still) still = still && rest && have[static_cast<size_t>(k)];
    if (u.required) complete = complete && have[static_cast<size_t>(k)];
  }
  out.still = still;
  out.q1_rate_radps = slew_.rate_lp_radps();
  out.q1_rad = slew_.angle_rad();
  out.q2_rate_radps = lift_.rate_lp_radps();
  out.q3_rate_radps = transfer_.rate_lp_radps();
  if (angles_calibrated_ && complete) {
    if (pose_cal_->model) {
      // The fitted model (pose_model.hpp): the clamp offsets are in the
      // gammas already (the compensation used them), the bending terms take
      // the pose, from the last estimate and once more from this one.
      pose::ModelSample s;
      s.gamma_rad = out.gamma_rad;
      s.valid = out.gamma_valid;
      pose::ModelAngles q = pose::evaluate(*pose_cal_->model, s, pose::bend_regressors(q_current_.q2_rad, q_current_.q3_rad));
      q = pose::evaluate(*pose_cal_->model, s, pose::bend_regressors(q.q2_rad, q.q3_rad));
      out.q2_rad = q.q2_rad;
      out.q3_rad = q.q3_rad;
    } else {
      // eqs. 8 and 9; unit 2, where it streams, averaged with unit 3 for q3.
      const pose::JointAngles q =
          pose::estimate_joint_angles(*pose_cal_, out.gamma_rad[3], out.gamma_rad[4], out.gamma_rad[5],
                                      have[2] ? std::optional<double>(out.gamma_rad[2]) : std::nullopt);
      out.q2_rad = q.q2_rad;
      out.q3_rad = q.q3_rad;
    }
    q_current_.q2_rad = out.q2_rad;
    q_current_.q3_rad = out.q3_rad;
    const pose::EnvelopeCheck env = pose::check_envelope(pose_cal_->envelope, out.q2_rad, out.q3_rad, slew_.rate_lp_radps());
    out.q2_extrapolated = env.q2;
    out.q3_extrapolated = env.q3;
  } else {
    out.q2_rad = out.q3_rad = kNaN;
  }
  q_current_.q1_rad = slew_.angle_rad();
  ++stats_.angles;
  if (on_angles) on_angles(out);
}

std::optional<double> Pipeline::span2_length_m() const {
  if (!have_reference_) return std::nullopt;
  return kinematics_.unit_arc_m(3, q_current_) - kinematics_.unit_arc_m(2, q_current_);
}

void Pipeline::handle_events() {
  auto& events = detector().events();
  if (events.empty()) return;
  for (const auto& e : events) {
    const auto length = span2_length_m();
    if (on_impact_event) on_impact_event(e, length);
    if (!impact_cal_) continue;
    ImpactOutput out;
    out.event = e;
    // Span 2's travel time follows the telescope: from the ECU's extension
    // when the calibration knew it too, else from the events that cross
    // span 2 (impacts::Span2Tracker).
    const auto& wave = impact_cal_->locator.wave();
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
    detector().flush();
    handle_events();
  }
  emit_grid();
}

impacts::EventDetector& Pipeline::detector() {
  return std::visit([](auto& d) -> impacts::EventDetector& { return d; }, detector_);
}

UnitState Pipeline::unit(int unit) const {
  const Unit& u = units_[static_cast<size_t>(unit - 1)];
  UnitState s;
  static_cast<UnitIntakeStatus&>(s) = u.front.status();
  static_cast<UnitAttitudeStatus&>(s) = u.attitude;
  return s;
}

PipelineState Pipeline::state() const {
  PipelineState s;
  for (size_t i = 0; i < kUnits; ++i) {
    const Unit& u = units_[i];
    s.units[i] = {u.front.state(), u.start, u.filter.state(), u.stillness.state(), u.attitude, u.gammas};
  }
  s.slew = slew_.state();
  s.lift = lift_.state();
  s.transfer = transfer_.state();
  s.grid = grid_.state();
  std::visit([&s](const auto& d) { s.detector = d.state(); }, detector_);
  s.span2 = span2_.state();
  s.have_reference = have_reference_;
  s.q_current = q_current_;
  s.newest_s = newest_s_;
  s.stats = stats_;
  return s;
}

void Pipeline::set_state(const PipelineState& state) {
  // The detector first: it is the part that can refuse.
  std::visit(
      [&state](auto& d) {
        using Kind = std::decay_t<decltype(d)>;
        const auto* s = std::get_if<typename Kind::State>(&state.detector);
        if (s == nullptr)
          throw std::invalid_argument("Pipeline::set_state: a state of a pipeline with another detector");
        d.set_state(*s);
      },
      detector_);
  for (size_t i = 0; i < kUnits; ++i) {
    Unit& u = units_[i];
    const UnitPipelineState& us = state.units[i];
    u.front.set_state(us.front);
    u.start = us.start;
    u.filter.set_state(us.filter);
    u.stillness.set_state(us.stillness);
    u.attitude = us.attitude;
    u.gammas = us.gammas;
  }
  slew_.set_state(state.slew);
  lift_.set_state(state.lift);
  transfer_.set_state(state.transfer);
  grid_.set_state(state.grid);
  span2_.set_state(state.span2);
  have_reference_ = state.have_reference;
  q_current_ = state.q_current;
  newest_s_ = state.newest_s;
  stats_ = state.stats;
}

}  // namespace boomsense::pipeline
