#include "boomsense/pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "boomsense/protocol/frame.hpp"

namespace boomsense::pipeline {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d to_eigen(const calibration::Vec3& v) { return {v[0], v[1], v[2]}; }

bool in_range(int unit) { return unit >= 1 && unit <= kUnits; }

// The equations the pipeline implements fix what a topology may say: the
// slew axis is constant only in unit 5's frame, the slew acceleration and
// the plane axes are derived for units 2..5, and the joint angles (eqs. 8,
// 9) take the gammas of units 3, 4, 5 (2 optional).
void check_topology(const crane::CraneTopology& t) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("crane topology: " + what); };
  // Only unit 5's frame holds the slew axis fixed (pose::slew_axis_in_unit5).
  if (t.slew_unit != 5) fail("slew_unit must be unit 5 (the slew axis is derived in its frame)");
  for (int u : t.boom_units)
    if (u < 2 || u > 5 || u == t.slew_unit) fail("boom units must be units 2..5 other than the slew unit");
  for (int u : t.angle_units)
    if (u < 2 || u > 5) fail("angle units must be units 2..5");
  if (t.required_angle_units != std::vector<int>{3, 4, 5}) fail("the joint angles (eqs. 8, 9) need units 3, 4, 5");
  for (int u : t.required_angle_units)
    if (std::find(t.angle_units.begin(), t.angle_units.end(), u) == t.angle_units.end())
      fail("every required angle unit must be an angle unit");
  for (int u : t.still_units)
    if (std::find(t.angle_units.begin(), t.angle_units.end(), u) == t.angle_units.end())
      fail("still units must be angle units");
}

}  // namespace

const char* to_string(LocatorMethod method) {
  return method == LocatorMethod::kDesignDocument ? "design-document" : "wave";
}

std::optional<LocatorMethod> parse_locator_method(std::string_view name) {
  if (name == "wave") return LocatorMethod::kWave;
  if (name == "design-document") return LocatorMethod::kDesignDocument;
  return std::nullopt;
}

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
      slew_({params_.slew_rate_tau_s, params_.attitude.max_gap_s}),
      grid_(params_.grid),
      detector_(impact_cal_ ? impact_cal_->detector : impacts::DetectorParams{}) {
  const crane::CraneTopology& topo = crane_.topology;
  check_topology(topo);
  if (impact_cal_ && impact_cal_->method == LocatorMethod::kDesignDocument && !impact_cal_->design_document)
    throw std::invalid_argument("impact calibration: method design-document without its locator");
  for (auto& u : units_) {
    u.filter = attitude::DcmEkf(params_.attitude);
    u.stillness = StillnessDetector(params_.still);
  }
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
  q_current_.q4_m = params_.default_extension_m;
}

void Pipeline::push_reference(const crane::JointReference& ref) {
  q_current_.q4_m = ref.q.q4_m;
  if (!pose_cal_) {  // calibration drive: the reference is the best pose we have
    q_current_.q2_rad = ref.q.q2_rad;
    q_current_.q3_rad = ref.q.q3_rad;
  }
}

void Pipeline::set_path_delay(uint32_t serial, double min_delay_s) {
  const auto unit_no = crane_.unit_of_serial(serial);
  if (!unit_no || !in_range(*unit_no)) return;
  Unit& u = units_[static_cast<size_t>(*unit_no - 1)];
  u.clock.set_min_delay_s(min_delay_s);
  u.state.path_delay_s = min_delay_s;
}

void Pipeline::push(const protocol::RecordingRow& row) {
  ++stats_.rows;
  const auto unit_no = crane_.unit_of_serial(row.frame.serial);
  if (!unit_no || !in_range(*unit_no)) {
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
  if (u.slew) {
    // The slew unit turns with the slew column: its bias-corrected gyro
    // about the slew axis is the slew rate (plus the tractor's negligible yaw).
    slew_.update(t_s, (gyro - u.filter.state().gyro_bias_radps).dot(slew_axis_));
  }
  if (params_.compensate_slew && u.boom && slew_.started()) {
    // f = a + g up: remove the slew's share of a (centripetal + tangential).
    accel_used -= pose::slew_acceleration_in_unit(kinematics_, unit, q_current_, slew_.rate_lp_radps(),
                                                  slew_.accel_radps2());
  }
  const attitude::Output out = u.filter.update(t_s, gyro, accel_used);
  if (out.status == attitude::Status::kRejectedNonFinite || out.status == attitude::Status::kRejectedTime) return;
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
    detector_.push(unit, t_s, out.transient_accel_mps2.norm());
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
    if (u.still) still = still && rest && have[static_cast<size_t>(k)];
    if (u.required) complete = complete && have[static_cast<size_t>(k)];
  }
  out.still = still;
  out.q1_rate_radps = slew_.rate_lp_radps();
  out.q1_rad = slew_.q1_rad();
  if (pose_cal_ && complete) {
    // eqs. 8 and 9; unit 2, where it streams, averaged with unit 3 for q3.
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
  q_current_.q1_rad = slew_.q1_rad();
  ++stats_.angles;
  if (on_angles) on_angles(out);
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
    if (impact_cal_->method == LocatorMethod::kDesignDocument) out.location = out.design_document;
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
