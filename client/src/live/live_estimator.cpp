#include "boomsense/live/live_estimator.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "boomsense/daemon/log.hpp"

namespace boomsense::live {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int64_t kRateWindow_us = 1'000'000;
}  // namespace

void LatencyHistogram::add_us(int64_t latency_us) {
  if (latency_us < 0) latency_us = 0;
  const auto bin = static_cast<size_t>(latency_us / kBin_us);
  ++bins_[std::min(bin, kBins)];
  ++count_;
  max_us_ = std::max(max_us_, latency_us);
  sum_us_ += latency_us;
}

uint64_t LatencyHistogram::count_below_us(int64_t bound_us) const {
  if (bound_us <= 0) return 0;
  const auto bins = std::min(static_cast<size_t>(bound_us / kBin_us), kBins);
  uint64_t n = 0;
  for (size_t i = 0; i < bins; ++i) n += bins_[i];
  return n;
}

double LatencyHistogram::quantile_us(double p) const {
  if (count_ == 0) return 0;
  const auto rank = static_cast<uint64_t>(std::ceil(p * static_cast<double>(count_)));
  uint64_t seen = 0;
  for (size_t i = 0; i <= kBins; ++i) {
    seen += bins_[i];
    if (seen >= rank && bins_[i] > 0) {
      if (i == kBins) return max_us();
      return std::min(static_cast<double>((static_cast<int64_t>(i) + 1) * kBin_us), max_us());
    }
  }
  return max_us();
}

LiveEstimator::LiveEstimator(pipeline::PipelineInputs inputs, const daemon::Clock& clock, LiveSettings settings)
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
  for (const auto& [unit, serial] : inputs.crane.serial_by_unit) unit_by_serial_.emplace_back(serial, unit);
  server_of_unit_.fill(-1);
  pipe_.on_angles = [this](const pipeline::AngleOutput& o) {
    if (std::isnan(o.q2_rad)) return;  // no pose calibration: gammas only
    crane::JointState q;
    q.q1_rad = o.q1_rad;
    q.q2_rad = o.q2_rad;
    q.q3_rad = o.q3_rad;
    q.q4_m = q4_m_;
    AngleView v = side_view(q);
    v.t_s = o.t_s;
    v.q1_rate_degps = o.q1_rate_radps / kDeg;
    v.still = o.still;
    v.q2_extrapolated = o.q2_extrapolated;
    v.q3_extrapolated = o.q3_extrapolated;
    estimate_ = std::move(v);
    ++angle_outputs_;
    // Published: the angle is in the state the view and the page read.
    const int64_t now_us = clock_.realtime_us();
    latency_.add_us(now_us - current_recv_us_);
    processing_.add_us(now_us - current_read_us_);
  };
  pipe_.on_impact = [this](const pipeline::ImpactOutput& o) {
    ++impacts_total_;
    impacts_.push_front(o);
    while (impacts_.size() > settings_.max_impacts) impacts_.pop_back();
    if (record_capacity_ == 0) return;
    ImpactRecord r;
    r.id = impacts_total_;
    r.t_s = o.event.time_s;
    r.primary_unit = o.event.primary_unit;
    r.span = o.location.span;
    r.position = o.location.position;
    const crane::JointState q = pipe_.current_pose();
    const Eigen::Vector3d p =
        pipe_.kinematics().point_at_arc(pipe_.kinematics().span_arc_m(o.location.span, o.location.position, q), q);
    r.at_m = {p.x(), p.y(), p.z()};
    r.magnitude_mps2 = o.event.magnitude_mps2;
    r.units_detected = o.event.detected_count();
    r.fit_cost = o.location.cost;
    if (records_.size() >= record_capacity_) {
      records_.erase(records_.begin());
      ++records_dropped_;
    }
    records_.push_back(r);
  };
}

AngleView LiveEstimator::side_view(const crane::JointState& q) const {
  AngleView v;
  v.valid = true;
  v.q1_deg = q.q1_rad / kDeg;
  v.q2_deg = q.q2_rad / kDeg;
  v.q3_deg = q.q3_rad / kDeg;
  v.q4_m = q.q4_m;
  // The boom's vertical plane: turn the base frame by -q1 about z, keep x
  // (radial) and z (height).
  const double c = std::cos(q.q1_rad), s = std::sin(q.q1_rad);
  for (const Eigen::Vector3d& p : pipe_.kinematics().centre_line(q)) v.boom.push_back({c * p.x() + s * p.y(), p.z()});
  const Eigen::Vector3d tool = pipe_.kinematics().tip(q).translation();
  v.tool_m = {tool.x(), tool.y(), tool.z()};
  return v;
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
  for (const auto& [serial, unit] : unit_by_serial_) {
    if (serial != row.frame.serial) continue;
    const pipeline::UnitState& st = pipe_.unit(unit);
    auto& logged = restarts_logged_[static_cast<size_t>(unit)];
    if (st.counter_restarts != logged) {
      // Said once per restart: the operator sees why the unit's clock offset moved.
      logged = st.counter_restarts;
      daemon::log(daemon::LogLevel::kWarning,
                  "unit {} (serial {}): device counter restarted (power cycle?); clock alignment re-locking, "
                  "restart {}",
                  unit, serial, logged);
    }
    break;
  }
}

void LiveEstimator::push_reference(const crane::JointReference& ref) {
  ++reference_samples_;
  q4_m_ = ref.q.q4_m;
  pipe_.push_reference(ref);
  AngleView v = side_view(ref.q);
  v.t_s = ref.t_s;
  reference_ = std::move(v);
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

std::vector<ImpactRecord> LiveEstimator::take_impact_records() {
  std::vector<ImpactRecord> out;
  out.swap(records_);
  return out;
}

Snapshot LiveEstimator::snapshot() {
  Snapshot s;
  const int64_t now_us = clock_.realtime_us();
  s.now_s = static_cast<double>(now_us) * 1e-6;
  s.sequence = ++sequence_;
  s.estimate = estimate_;
  s.reference = reference_;
  for (int unit = 1; unit <= pipeline::kUnits; ++unit) {
    const pipeline::UnitState& st = pipe_.unit(unit);
    UnitView u;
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
      u.clock_offset_change_ms = (st.clock_offset_s - first) * 1e3;
    }
    u.drift_ppm = st.clock_drift_ppm;
    u.path_delay_ms = st.path_delay_s * 1e3;
    u.at_rest = st.at_rest;
    s.units.push_back(u);
  }
  for (const auto& o : impacts_) {
    if (s.now_s - o.event.time_s > settings_.impact_memory_s) continue;
    ImpactView v;
    v.t_s = o.event.time_s;
    v.age_s = s.now_s - o.event.time_s;
    v.primary_unit = o.event.primary_unit;
    v.span = o.location.span;
    v.position = o.location.position;
    v.magnitude_mps2 = o.event.magnitude_mps2;
    crane::JointState q = pipe_.current_pose();
    const Eigen::Vector3d p =
        pipe_.kinematics().point_at_arc(pipe_.kinematics().span_arc_m(o.location.span, o.location.position, q), q);
    const double c = std::cos(q.q1_rad), sn = std::sin(q.q1_rad);
    v.at = {c * p.x() + sn * p.y(), p.z()};
    s.impacts.push_back(v);
  }
  s.rows = rows_;
  s.angle_outputs = angle_outputs_;
  s.impacts_total = impacts_total_;
  s.reference_samples = reference_samples_;
  s.unknown_serial = pipe_.stats().unknown_serial;
  s.latency_count = latency_.count();
  s.latency_p50_ms = latency_.quantile_us(0.5) * 1e-3;
  s.latency_p99_ms = latency_.quantile_us(0.99) * 1e-3;
  s.latency_max_ms = latency_.max_us() * 1e-3;
  s.processing_p99_ms = processing_.quantile_us(0.99) * 1e-3;
  s.pose_calibrated = pose_calibrated_;
  s.impacts_calibrated = impacts_calibrated_;
  return s;
}

namespace {

// Finite numbers only: JSON has no NaN.
double fin(double x) { return std::isfinite(x) ? x : 0.0; }

nlohmann::json angles_json(const AngleView& v) {
  if (!v.valid) return nullptr;
  nlohmann::json boom = nlohmann::json::array();
  for (const auto& p : v.boom) boom.push_back({fin(p[0]), fin(p[1])});
  return {{"t_s", v.t_s},
          {"q1_deg", fin(v.q1_deg)},
          {"q2_deg", fin(v.q2_deg)},
          {"q3_deg", fin(v.q3_deg)},
          {"q4_m", fin(v.q4_m)},
          {"q1_rate_degps", fin(v.q1_rate_degps)},
          {"still", v.still},
          {"q2_extrapolated", v.q2_extrapolated},
          {"q3_extrapolated", v.q3_extrapolated},
          {"boom", boom}};
}

}  // namespace

std::string to_json(const Snapshot& s) {
  nlohmann::json units = nlohmann::json::array();
  for (const auto& u : s.units) {
    units.push_back({{"unit", u.unit},
                     {"serial", u.serial},
                     {"seen", u.seen},
                     {"stale", u.stale},
                     {"frames", u.frames},
                     {"rate_hz", fin(u.rate_hz)},
                     {"lost", u.lost},
                     {"counter_restarts", u.counter_restarts},
                     {"temp_degC", fin(u.temp_degC)},
                     {"clock_offset_s", fin(u.clock_offset_s)},
                     {"clock_offset_change_ms", fin(u.clock_offset_change_ms)},
                     {"drift_ppm", fin(u.drift_ppm)},
                     {"path_delay_ms", fin(u.path_delay_ms)},
                     {"at_rest", u.at_rest}});
  }
  nlohmann::json impacts = nlohmann::json::array();
  for (const auto& i : s.impacts) {
    impacts.push_back({{"t_s", i.t_s},
                       {"age_s", fin(i.age_s)},
                       {"primary_unit", i.primary_unit},
                       {"span", i.span},
                       {"position", fin(i.position)},
                       {"magnitude_mps2", fin(i.magnitude_mps2)},
                       {"at", {fin(i.at[0]), fin(i.at[1])}}});
  }
  const nlohmann::json j = {{"now_s", s.now_s},
                            {"sequence", s.sequence},
                            {"estimate", angles_json(s.estimate)},
                            {"reference", angles_json(s.reference)},
                            {"units", units},
                            {"impacts", impacts},
                            {"rows", s.rows},
                            {"angle_outputs", s.angle_outputs},
                            {"impacts_total", s.impacts_total},
                            {"reference_samples", s.reference_samples},
                            {"unknown_serial", s.unknown_serial},
                            {"pose_calibrated", s.pose_calibrated},
                            {"impacts_calibrated", s.impacts_calibrated},
                            {"latency",
                             {{"count", s.latency_count},
                              {"p50_ms", s.latency_p50_ms},
                              {"p99_ms", s.latency_p99_ms},
                              {"max_ms", s.latency_max_ms},
                              {"processing_p99_ms", s.processing_p99_ms}}}};
  return j.dump();
}

std::vector<std::string> render_terminal(const Snapshot& s) {
  std::vector<std::string> out;
  const time_t t = static_cast<time_t>(s.now_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  out.push_back(fmt::format(
      "boomsense live  {:04}-{:02}-{:02} {:02}:{:02}:{:02} UTC   rows {}   angles {}   impacts {}", tm.tm_year + 1900,
      tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, s.rows, s.angle_outputs, s.impacts_total));
  out.emplace_back();
  out.push_back("              slew q1    lift q2  transfer q3   slew rate   ext q4");
  auto angle_line = [](const char* name, const AngleView& v, bool rate) {
    if (!v.valid) return fmt::format("{:<12}      --         --          --          --        --", name);
    const std::string rate_text = rate ? fmt::format("{:>8.2f} deg/s", v.q1_rate_degps) : "      --      ";
    return fmt::format("{:<12}{:>8.2f} deg{:>8.2f} deg{:>9.2f} deg{}{:>7.2f} m", name, v.q1_deg, v.q2_deg, v.q3_deg,
                       rate_text, v.q4_m);
  };
  out.push_back(angle_line("estimate", s.estimate, true));
  if (s.reference.valid) {
    out.push_back(angle_line("CAN ref", s.reference, false));
    if (s.estimate.valid)
      out.push_back(fmt::format("{:<12}            {:>8.2f} deg{:>9.2f} deg", "error",
                                s.estimate.q2_deg - s.reference.q2_deg, s.estimate.q3_deg - s.reference.q3_deg));
  } else {
    out.push_back("CAN ref       (no reference)");
  }
  if (!s.pose_calibrated) out.push_back("(no pose.json in the calibration directory: joint angles unavailable)");
  if (s.estimate.valid && (s.estimate.q2_extrapolated || s.estimate.q3_extrapolated))
    out.push_back(fmt::format("(outside the calibration drive's poses or slew rates: {}{}{} extrapolated)",
                              s.estimate.q2_extrapolated ? "lift" : "",
                              s.estimate.q2_extrapolated && s.estimate.q3_extrapolated ? " and " : "",
                              s.estimate.q3_extrapolated ? "transfer" : ""));
  out.emplace_back();
  out.push_back("unit   serial   frames      rate     lost    temp   clock offset change    drift   rest");
  for (const auto& u : s.units) {
    if (!u.seen) {
      out.push_back(fmt::format("{:>4} {:>8}   --Error-- no frames", u.unit, u.serial));
      continue;
    }
    out.push_back(fmt::format("{:>4} {:>8} {:>8} {:>7.0f} Hz {:>6} {:>6.2f} C {:>+15.3f} ms {:>6.1f} ppm  {}{}", u.unit,
                              u.serial, u.frames, u.rate_hz, u.lost, u.temp_degC, u.clock_offset_change_ms, u.drift_ppm,
                              u.at_rest ? "yes" : "no ", u.stale ? "  --Error-- silent" : ""));
  }
  out.emplace_back();
  if (s.impacts.empty()) {
    out.push_back(s.impacts_calibrated ? "impacts: none in the last 30 s"
                                       : "impacts: not calibrated (no impacts.json)");
  } else {
    out.push_back("impacts (newest first)   age      span  position  primary  magnitude");
    for (const auto& i : s.impacts)
      out.push_back(fmt::format("                       {:>5.1f} s   {:>4}  {:>8.2f}  {:>7}  {:>6.1f} m/s^2", i.age_s,
                                i.span, i.position, i.primary_unit, i.magnitude_mps2));
  }
  out.push_back(
      fmt::format("latency frame->angle p50 {:.3f} p99 {:.3f} max {:.3f} ms ({} outputs; estimator p99 {:.3f} ms)",
                  s.latency_p50_ms, s.latency_p99_ms, s.latency_max_ms, s.latency_count, s.processing_p99_ms));
  return out;
}

}  // namespace boomsense::live
