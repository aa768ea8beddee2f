#include "boomsense/impacts/design_document_locator.hpp"

#include <nlohmann/json.hpp>

#include <map>
#include <stdexcept>

#include "boomsense/protocol/json_integer.hpp"
#include "locator_internal.hpp"

namespace boomsense::impacts {

using namespace detail;  // the locators' shared helpers (locator_internal.hpp)

int DesignDocumentLocator::decide_span(const ImpactEvent& e) {
  const int p = e.primary_unit;
  const auto dt = [&](int unit) -> double {
    if (unit < 1 || unit > kUnitCount || !e.units[ui(unit)].detected) return kInf;
    return e.units[ui(unit)].crossing_s - e.units[ui(p)].crossing_s;
  };
  switch (p) {
    case 1: return 1;  // the tool end: span 1
    case 2: return 2;  // too close to call: always the upper span (toward unit 3)
    case 3: {          // base side: half the difference plus 4 ms
      const double tip = dt(2), base = dt(4) / 2.0 + 0.004;
      return tip <= base ? 2 : 3;
    }
    case 4: {  // tip side difference divided by three
      const double tip = dt(3) / 3.0, base = dt(5);
      return tip <= base ? 3 : 4;
    }
    case 5: return dt(4) < 0.0035 ? 4 : 5;
    default: return 5;  // unit 6: the chassis end
  }
}

DesignDocumentLocator DesignDocumentLocator::fit(const std::vector<CalibrationStrike>& strikes) {
  struct Acc {
    std::vector<double> dt, pos;
  };
  std::array<std::array<Acc, 2>, kUnitCount> acc;
  for (const auto& s : strikes) {
    const int p = s.event.primary_unit;
    if (p < 1 || p > kUnitCount) continue;
    // Primary unit not at either end of the span: discarded (section 4.4.2).
    int side = -1;
    if (s.span == p)
      side = 1;
    else if (s.span == p - 1)
      side = 0;
    if (side < 0) continue;
    const int neighbour = side == 0 ? p - 1 : p + 1;
    if (neighbour < 1 || neighbour > kUnitCount || !s.event.units[ui(neighbour)].detected) continue;
    const double dt = s.event.units[ui(neighbour)].crossing_s - s.event.units[ui(p)].crossing_s;
    acc[ui(p)][static_cast<size_t>(side)].dt.push_back(dt);
    acc[ui(p)][static_cast<size_t>(side)].pos.push_back(s.position);
  }
  DesignDocumentLocator loc;
  int fitted = 0;
  for (size_t u = 0; u < acc.size(); ++u) {
    for (size_t side = 0; side < 2; ++side) {
      const Acc& a = acc[u][side];
      Line& line = loc.lines_[u][side];
      line.count = static_cast<int>(a.dt.size());
      if (a.dt.size() < 2) continue;
      double mt = 0, mp = 0;
      for (size_t i = 0; i < a.dt.size(); ++i) {
        mt += a.dt[i];
        mp += a.pos[i];
      }
      mt /= static_cast<double>(a.dt.size());
      mp /= static_cast<double>(a.dt.size());
      double sxx = 0, sxy = 0;
      for (size_t i = 0; i < a.dt.size(); ++i) {
        sxx += (a.dt[i] - mt) * (a.dt[i] - mt);
        sxy += (a.dt[i] - mt) * (a.pos[i] - mp);
      }
      line.fitted = true;
      line.slope_per_s = sxx > 0 ? sxy / sxx : 0.0;
      line.offset = mp - line.slope_per_s * mt;
      line.max_dt_s = *std::max_element(a.dt.begin(), a.dt.end());
      ++fitted;
    }
  }
  if (fitted == 0)
    throw std::runtime_error(
        "design-document locator: no (primary unit, side) has 2 or more strikes with a detecting neighbour");
  return loc;
}

ImpactLocation DesignDocumentLocator::locate(const ImpactEvent& e) const {
  ImpactLocation out;
  const int p = e.primary_unit;
  if (p < 1 || p > kUnitCount) return out;
  out.span = decide_span(e);
  const int side = out.span == p ? 1 : 0;
  const Line& line = lines_[ui(p)][static_cast<size_t>(side)];
  const int neighbour = side == 0 ? p - 1 : p + 1;
  if (!line.fitted) {
    out.position = side == 1 ? 0.25 : 0.75;  // no fit: the half next to the primary unit
  } else {
    const bool seen = neighbour >= 1 && neighbour <= kUnitCount && e.units[ui(neighbour)].detected;
    const double dt = seen ? e.units[ui(neighbour)].crossing_s - e.units[ui(p)].crossing_s : line.max_dt_s;
    out.position = std::clamp(line.offset + line.slope_per_s * dt, 0.0, 1.0);
  }
  out.located = true;
  return out;
}

void DesignDocumentLocator::to_json(nlohmann::json& out) const {
  out = nlohmann::json::array();
  for (size_t u = 0; u < lines_.size(); ++u)
    for (size_t side = 0; side < 2; ++side) {
      const Line& l = lines_[u][side];
      out.push_back({{"primary_unit", u + 1},
                     {"side", side == 0 ? "tip" : "base"},
                     {"fitted", l.fitted},
                     {"offset", l.offset},
                     {"slope_per_s", l.slope_per_s},
                     {"max_dt_s", l.max_dt_s},
                     {"strikes", l.count}});
    }
}

DesignDocumentLocator DesignDocumentLocator::from_json(const nlohmann::json& in) {
  DesignDocumentLocator loc;
  for (const auto& j : in) {
    const int unit = static_cast<int>(protocol::json_integer(j.at("primary_unit"), "design_document: primary_unit", 1, kUnitCount));
    const std::string side = j.at("side").get<std::string>();
    if (unit < 1 || unit > kUnitCount || (side != "tip" && side != "base"))
      throw std::runtime_error("design_document: bad primary_unit or side");
    Line& l = loc.lines_[ui(unit)][side == "tip" ? 0u : 1u];
    l.fitted = j.at("fitted").get<bool>();
    l.offset = j.at("offset").get<double>();
    l.slope_per_s = j.at("slope_per_s").get<double>();
    l.max_dt_s = j.at("max_dt_s").get<double>();
    l.count = static_cast<int>(protocol::json_integer(j.at("strikes"), "design_document: strikes", 0, 1'000'000));
  }
  return loc;
}

}  // namespace boomsense::impacts
