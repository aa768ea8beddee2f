// The design document's locator (section 4.4.2 as written; locator.hpp).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <vector>

#include "boomsense/impacts/locator_types.hpp"

namespace boomsense::impacts {

class DesignDocumentLocator {
 public:
  // Throws std::runtime_error when no (primary unit, side) has two strikes.
  static DesignDocumentLocator fit(const std::vector<CalibrationStrike>& strikes);
  ImpactLocation locate(const ImpactEvent& event) const;
  // Side decision of section 4.4.2: the span for the event's primary unit.
  static int decide_span(const ImpactEvent& event);

  void to_json(nlohmann::json& out) const;
  static DesignDocumentLocator from_json(const nlohmann::json& in);

 private:
  struct Line {
    bool fitted = false;
    double offset = 0, slope_per_s = 0;  // position = offset + slope * dt
    double max_dt_s = 0;                 // largest calibration dt (for a missing neighbour)
    int count = 0;
  };
  // [primary unit 1..6][side: 0 tip, 1 base]
  std::array<std::array<Line, 2>, kUnitCount> lines_{};
};

}  // namespace boomsense::impacts
