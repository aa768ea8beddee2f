#include "boomsense/live/telemetry.hpp"

#include <nlohmann/json.hpp>

#include "status_json.hpp"

namespace boomsense::live {

namespace {
using json_edge::fin;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

nlohmann::json point(const Eigen::Vector3d& p) { return {fin(p.x()), fin(p.y()), fin(p.z())}; }
}  // namespace

std::string pose_payload(const Snapshot& s) {
  const PoseEstimate& e = s.estimate;
  if (!e.valid) return {};
  const JointQualities& q = e.quality;
  const nlohmann::json j = {
      {"t_s", e.t_s},
      {"q1_deg", fin(e.q.q1_rad / kDeg)},
      {"q2_deg", fin(e.q.q2_rad / kDeg)},
      {"q3_deg", fin(e.q.q3_rad / kDeg)},
      {"q4_m", fin(e.q.q4_m)},
      {"slew_rate_degps", fin(e.q1_rate_radps / kDeg)},
      {"tool_m", point(e.tool_m)},
      {"still", e.still},
      {"quality", {{"q1", to_string(q.q1)}, {"q2", to_string(q.q2)}, {"q3", to_string(q.q3)}, {"q4", to_string(q.q4)}}}};
  return j.dump();
}

std::string impact_payload(const ImpactEstimate& i) {
  const nlohmann::json j = {{"id", i.id},
                            {"t_s", i.t_s},
                            {"span", i.span},
                            {"position", fin(i.position)},
                            {"at_m", point(i.at_m)},
                            {"magnitude_mps2", fin(i.magnitude_mps2)},
                            {"primary_unit", i.primary_unit},
                            {"units_detected", i.units_detected},
                            {"fit_cost", fin(i.fit_cost)}};
  return j.dump();
}

std::string units_payload(const Snapshot& s) {
  nlohmann::json units = nlohmann::json::array();
  for (const auto& u : s.units) units.push_back(json_edge::unit_status(u));
  const nlohmann::json j = {{"t_s", s.now_s}, {"units", units}};
  return j.dump();
}

}  // namespace boomsense::live
