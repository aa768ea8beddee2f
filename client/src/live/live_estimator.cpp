#include "boomsense/live/live_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace boomsense::live {

namespace {
constexpr int64_t kRateWindow_us = 1'000'000;
constexpr double kReferenceFresh_s = 1.0;  // q4 is the ECU's while its reference is this recent
}  // namespace

LiveEstimator::LiveEstimator(calibration_files::PipelineInputs inputs, const daemon::Clock& clock,
                             LiveSettings settings)
    : clock_(clock),
      settings_(settings),
      pose_calibrated_(inputs.pose.has_value()),
      impacts_calibrated_(inputs.impacts.has_value()),
      pipe_(inputs.crane, std::move(inputs.imu), std::move(inputs.pose), std::move(inputs.impacts),
            [this] {
              pipeline::PipelineParams p;
              p.detect_impacts = impacts_calibrated_;  // as `boomsense replay`
              return p;
            }()),
      q4_m_(pipeline::PipelineParams{}.default_extension_m) {
  sources_.q1 = {crane::kTopology.slew_unit};
  for (const auto& [unit, serial] : inputs.crane.serial_by_unit) unit_by_serial_.emplace_back(serial, unit);
  server_of_unit_.fill(-1);
  pipe_.on_angles = [this](const pipeline::AngleOutput& o) {
    if (std::isnan(o.q2_rad)) return;  // no pose calibration: gammas only
    crane::JointState q;
    q.q1_rad = o.q1_rad;
    q.q2_rad = o.q2_rad;
    q.q3_rad = o.q3_rad;
    q.q4_m = q4_m_;
    PoseEstimate e = pose_of(q);
    e.t_s = o.t_s;
    e.q1_rate_radps = o.q1_rate_radps;
    e.still = o.still;
    e.quality.q2 = o.q2_extrapolated ? JointQuality::kExtrapolated : JointQuality::kOk;
    e.quality.q3 = o.q3_extrapolated ? JointQuality::kExtrapolated : JointQuality::kOk;
    estimate_ = std::move(e);
    ++angle_outputs_;
    // Published: the angle is in the state the channels read.
    const int64_t now_us = clock_.realtime_us();
    latency_.add_us(now_us - current_recv_us_);
    processing_.add_us(now_us - current_read_us_);
    if (on_estimate) on_estimate(estimate_);  // after the measurement: not the estimator's latency
  };
  pipe_.on_impact = [this](const pipeline::ImpactOutput& o) {
    ++impacts_total_;
    const ImpactEstimate i = impact_of(o);
    recent_impacts_.push_front(i);
    while (recent_impacts_.size() > settings_.max_impacts) recent_impacts_.pop_back();
    if (record_capacity_ == 0) return;
    if (records_.size() >= record_capacity_) {
      records_.erase(records_.begin());
      ++records_dropped_;
    }
    records_.push_back(i);
  };
}

PoseEstimate LiveEstimator::pose_of(const crane::JointState& q) const {
  PoseEstimate e;
  e.valid = true;
  e.q = q;
  e.centre_line_m = pipe_.kinematics().centre_line(q);
  e.tool_m = pipe_.kinematics().tip(q).translation();
  return e;
}

// The one place an impact is put on the boom: when it comes out, on the pose
// the pipeline holds then (its latest estimate, 0.1-0.3 s after the onset).
ImpactEstimate LiveEstimator::impact_of(const pipeline::ImpactOutput& o) const {
  ImpactEstimate i;
  i.id = impacts_total_;
  i.t_s = o.event.time_s;
  i.primary_unit = o.event.primary_unit;
  i.span = o.location.span;
  i.position = o.location.position;
  const crane::JointState& q = pipe_.current_pose();
  const crane::Kinematics& k = pipe_.kinematics();
  i.at_m = k.point_at_arc(k.span_arc_m(o.location.span, o.location.position, q), q);
  i.slew_rad = q.q1_rad;
  i.magnitude_mps2 = o.event.magnitude_mps2;
  i.units_detected = o.event.detected_count();
  i.fit_cost = o.location.cost;
  return i;
}

void LiveEstimator::push(size_t server_index, const protocol::RecordingRow& row) {
  ++rows_;
  current_recv_us_ = row.recv_time_us;
  current_read_us_ = clock_.realtime_us();
  for (const auto& [serial, unit] : unit_by_serial_) {
    if (serial != row.frame.serial) continue;
    server_of_unit_[static_cast<size_t>(unit)] = static_cast<int>(server_index);
    auto& recent = recent_recv_us_[static_cast<size_t>(unit)];
    recent.push_back(row.recv_time_us);
    while (!recent.empty() && recent.front() <= row.recv_time_us - kRateWindow_us) recent.pop_front();
    break;
  }
  pipe_.push(row);
}

void LiveEstimator::push_reference(const crane::JointReference& ref) {
  ++reference_samples_;
  q4_m_ = ref.q.q4_m;
  pipe_.push_reference(ref);
  PoseEstimate e = pose_of(ref.q);
  e.t_s = ref.t_s;
  e.quality = {JointQuality::kReference, JointQuality::kReference, JointQuality::kReference,
               JointQuality::kReference};
  reference_ = std::move(e);
}

bool LiveEstimator::unit_silent(int unit, int64_t now_us) const {
  if (unit < 1 || unit > pipeline::kUnits) return true;
  const auto& recent = recent_recv_us_[static_cast<size_t>(unit)];
  return recent.empty() || recent.back() <= now_us - kRateWindow_us;
}

PoseEstimate LiveEstimator::estimate_at(int64_t now_us) const {
  PoseEstimate e = estimate_;
  const auto silent = [&](const std::vector<int>& units) {
    return std::any_of(units.begin(), units.end(), [&](int u) { return unit_silent(u, now_us); });
  };
  if (silent(sources_.q1)) e.quality.q1 = JointQuality::kStale;
  if (silent(sources_.q2)) e.quality.q2 = JointQuality::kStale;
  if (silent(sources_.q3)) e.quality.q3 = JointQuality::kStale;
  const double now_s = static_cast<double>(now_us) * 1e-6;
  e.quality.q4 = reference_.valid && now_s - reference_.t_s < kReferenceFresh_s ? JointQuality::kReference
                                                                                 : JointQuality::kAssumed;
  return e;
}

void LiveEstimator::keep_unit_motion() {
  pipe_.on_unit_sample = [this](int unit, double, const Eigen::Vector3d& accel, const Eigen::Vector3d& gyro) {
    if (unit < 1 || unit > pipeline::kUnits) return;
    MotionSums& m = motion_[static_cast<size_t>(unit)];
    m.pending_accel = accel;
    m.pending_gyro = gyro;
  };
  // The same sample after the filter (it may refuse it: then it counts not).
  pipe_.on_attitude = [this](int unit, double t_s, const attitude::Output& out) {
    if (unit < 1 || unit > pipeline::kUnits) return;
    MotionSums& m = motion_[static_cast<size_t>(unit)];
    m.gyro += m.pending_gyro - out.gyro_bias_radps;
    m.accel += m.pending_accel;
    ++m.n;
    m.last.t_s = t_s;
    m.last.up = out.up;
  };
}

UnitMotion LiveEstimator::take_unit_motion(int unit) {
  if (unit < 1 || unit > pipeline::kUnits) return {};
  MotionSums& m = motion_[static_cast<size_t>(unit)];
  if (m.n > 0) {
    const double n = static_cast<double>(m.n);
    m.last.valid = true;
    m.last.gyro_radps = m.gyro / n;
    m.last.accel_mps2 = m.accel / n;
    m.last.samples = m.n;
    m.gyro.setZero();
    m.accel.setZero();
    m.n = 0;
    return m.last;
  }
  UnitMotion again = m.last;
  again.samples = 0;
  return again;
}

std::vector<ImpactEstimate> LiveEstimator::take_impact_records() {
  std::vector<ImpactEstimate> out;
  out.swap(records_);
  return out;
}

Snapshot LiveEstimator::snapshot() {
  Snapshot s;
  const int64_t now_us = clock_.realtime_us();
  s.now_s = static_cast<double>(now_us) * 1e-6;
  s.sequence = ++sequence_;
  s.estimate = estimate_at(now_us);
  s.reference = reference_;
  for (int unit = 1; unit <= pipeline::kUnits; ++unit) {
    const pipeline::UnitState st = pipe_.unit(unit);
    UnitStatus u;
    u.unit = unit;
    for (const auto& [serial, n] : unit_by_serial_)
      if (n == unit) u.serial = serial;
    u.seen = st.seen || st.frames > 0;
    u.frames = st.frames;
    auto& recent = recent_recv_us_[static_cast<size_t>(unit)];
    while (!recent.empty() && recent.front() <= now_us - kRateWindow_us) recent.pop_front();
    u.rate_hz = static_cast<double>(recent.size()) * 1e6 / static_cast<double>(kRateWindow_us);
    u.stale = recent.empty();
    const int server = server_of_unit_[static_cast<size_t>(unit)];
    u.server_index = server;
    if (server >= 0 && static_cast<size_t>(server) < lost_by_server_.size())
      u.lost = lost_by_server_[static_cast<size_t>(server)];
    u.temp_degC = st.temp_degC;
    u.counter_restarts = st.counter_restarts;
    u.clock_offset_s = st.clock_offset_s;
    if (u.seen && st.clock_offset_s != 0.0) {
      auto& first = first_offset_s_[static_cast<size_t>(unit)];
      if (!have_offset_[static_cast<size_t>(unit)]) {
        first = st.clock_offset_s;
        have_offset_[static_cast<size_t>(unit)] = true;
      }
      u.clock_offset_change_s = st.clock_offset_s - first;
    }
    u.drift_ppm = st.clock_drift_ppm;
    u.path_delay_s = st.path_delay_s;
    u.at_rest = st.at_rest;
    s.units.push_back(u);
  }
  s.impact_memory_s = settings_.impact_memory_s;
  for (const ImpactEstimate& i : recent_impacts_)
    if (s.now_s - i.t_s <= settings_.impact_memory_s) s.impacts.push_back(i);
  s.rows = rows_;
  s.angle_outputs = angle_outputs_;
  s.impacts_total = impacts_total_;
  s.reference_samples = reference_samples_;
  s.unknown_serial = pipe_.stats().unknown_serial;
  s.latency.count = latency_.count();
  s.latency.p50_s = latency_.quantile_us(0.5) * 1e-6;
  s.latency.p99_s = latency_.quantile_us(0.99) * 1e-6;
  s.latency.max_s = latency_.max_us() * 1e-6;
  s.latency.processing_p99_s = processing_.quantile_us(0.99) * 1e-6;
  s.pose_calibrated = pose_calibrated_;
  s.impacts_calibrated = impacts_calibrated_;
  return s;
}

}  // namespace boomsense::live
