#include "boomsense/live/page_payload.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "status_json.hpp"

namespace boomsense::live {

namespace {

using json_edge::fin;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A base-frame point in the vertical plane of a boom slewed to `q1_rad`.
nlohmann::json side_view(const Eigen::Vector3d& p, double q1_rad) {
  const double c = std::cos(q1_rad), s = std::sin(q1_rad);
  return {fin(c * p.x() + s * p.y()), fin(p.z())};
}

nlohmann::json pose_json(const PoseEstimate& e) {
  if (!e.valid) return nullptr;
  nlohmann::json boom = nlohmann::json::array();
  for (const auto& p : e.centre_line_m) boom.push_back(side_view(p, e.q.q1_rad));
  return {{"t_s", e.t_s},
          {"q1_deg", fin(e.q.q1_rad / kDeg)},
          {"q2_deg", fin(e.q.q2_rad / kDeg)},
          {"q3_deg", fin(e.q.q3_rad / kDeg)},
          {"q4_m", fin(e.q.q4_m)},
          {"q1_rate_degps", fin(e.q1_rate_radps / kDeg)},
          {"still", e.still},
          {"q2_extrapolated", e.quality.q2 == JointQuality::kExtrapolated},
          {"q3_extrapolated", e.quality.q3 == JointQuality::kExtrapolated},
          {"quality",
           {{"q1", to_string(e.quality.q1)},
            {"q2", to_string(e.quality.q2)},
            {"q3", to_string(e.quality.q3)},
            {"q4", to_string(e.quality.q4)}}},
          {"boom", boom}};
}

}  // namespace

std::string page_payload(const Snapshot& s) {
  nlohmann::json units = nlohmann::json::array();
  for (const auto& u : s.units) units.push_back(json_edge::unit_status(u));
  nlohmann::json impacts = nlohmann::json::array();
  for (const auto& i : s.impacts) {
    impacts.push_back({{"t_s", i.t_s},
                       {"age_s", fin(s.now_s - i.t_s)},
                       {"primary_unit", i.primary_unit},
                       {"span", i.span},
                       {"position", fin(i.position)},
                       {"magnitude_mps2", fin(i.magnitude_mps2)},
                       // Where it struck, in the boom's plane at that time.
                       {"at", side_view(i.at_m, i.slew_rad)}});
  }
  const nlohmann::json j = {{"now_s", s.now_s},
                            {"sequence", s.sequence},
                            {"estimate", pose_json(s.estimate)},
                            {"reference", pose_json(s.reference)},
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
                             {{"count", s.latency.count},
                              {"p50_ms", s.latency.p50_s * 1e3},
                              {"p99_ms", s.latency.p99_s * 1e3},
                              {"max_ms", s.latency.max_s * 1e3},
                              {"processing_p99_ms", s.latency.processing_p99_s * 1e3}}}};
  return j.dump();
}

}  // namespace boomsense::live
