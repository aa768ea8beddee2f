#include "boomsense/live/terminal_text.hpp"

#include <ctime>

#include <fmt/format.h>

namespace boomsense::live {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::string angle_line(const char* name, const PoseEstimate& e, bool rate) {
  if (!e.valid) return fmt::format("{:<12}      --         --          --          --        --", name);
  const std::string rate_text = rate ? fmt::format("{:>8.2f} deg/s", e.q1_rate_radps / kDeg) : "      --      ";
  return fmt::format("{:<12}{:>8.2f} deg{:>8.2f} deg{:>9.2f} deg{}{:>7.2f} m", name, e.q.q1_rad / kDeg,
                     e.q.q2_rad / kDeg, e.q.q3_rad / kDeg, rate_text, e.q.q4_m);
}

}  // namespace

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
  out.push_back(angle_line("estimate", s.estimate, true));
  if (s.reference.valid) {
    out.push_back(angle_line("CAN ref", s.reference, false));
    if (s.estimate.valid)
      out.push_back(fmt::format("{:<12}            {:>8.2f} deg{:>9.2f} deg", "error",
                                (s.estimate.q.q2_rad - s.reference.q.q2_rad) / kDeg,
                                (s.estimate.q.q3_rad - s.reference.q.q3_rad) / kDeg));
  } else {
    out.push_back("CAN ref       (no reference)");
  }
  if (!s.pose_calibrated) out.push_back("(no pose.json in the calibration directory: joint angles unavailable)");
  const bool q2_out = s.estimate.quality.q2 == JointQuality::kExtrapolated;
  const bool q3_out = s.estimate.quality.q3 == JointQuality::kExtrapolated;
  if (s.estimate.valid && (q2_out || q3_out))
    out.push_back(fmt::format("(outside the calibration drive's poses or slew rates: {}{}{} extrapolated)",
                              q2_out ? "lift" : "", q2_out && q3_out ? " and " : "", q3_out ? "transfer" : ""));
  out.emplace_back();
  out.push_back("unit   serial   frames      rate     lost    temp   clock offset change    drift   rest");
  for (const auto& u : s.units) {
    if (!u.seen) {
      out.push_back(fmt::format("{:>4} {:>8}   --Error-- no frames", u.unit, u.serial));
      continue;
    }
    out.push_back(fmt::format("{:>4} {:>8} {:>8} {:>7.0f} Hz {:>6} {:>6.2f} C {:>+15.3f} ms {:>6.1f} ppm  {}{}", u.unit,
                              u.serial, u.frames, u.rate_hz, u.lost, u.temp_degC, u.clock_offset_change_s * 1e3,
                              u.drift_ppm, u.at_rest ? "yes" : "no ", u.stale ? "  --Error-- silent" : ""));
  }
  out.emplace_back();
  if (s.impacts.empty()) {
    out.push_back(s.impacts_calibrated ? fmt::format("impacts: none in the last {:g} s", s.impact_memory_s)
                                       : "impacts: not calibrated (no impacts.json)");
  } else {
    out.push_back("impacts (newest first)   age      span  position  primary  magnitude");
    for (const auto& i : s.impacts)
      out.push_back(fmt::format("                       {:>5.1f} s   {:>4}  {:>8.2f}  {:>7}  {:>6.1f} m/s^2",
                                s.now_s - i.t_s, i.span, i.position, i.primary_unit, i.magnitude_mps2));
  }
  out.push_back(
      fmt::format("latency frame->angle p50 {:.3f} p99 {:.3f} max {:.3f} ms ({} outputs; estimator p99 {:.3f} ms)",
                  s.latency.p50_s * 1e3, s.latency.p99_s * 1e3, s.latency.max_s * 1e3, s.latency.count,
                  s.latency.processing_p99_s * 1e3));
  return out;
}

}  // namespace boomsense::live
