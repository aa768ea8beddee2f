// JSON pieces two channels share (the page's snapshot and MQTT's units):
// one unit's status, numbers finite (JSON has no NaN). Internal to
// boomsense_egress.
#pragma once

#include <cmath>

#include <nlohmann/json.hpp>

#include "boomsense/live/estimate.hpp"

namespace boomsense::live::json_edge {

inline double fin(double x) { return std::isfinite(x) ? x : 0.0; }

// Times in milliseconds where a person reads them (offset change, path delay).
nlohmann::json unit_status(const UnitStatus& u);

}  // namespace boomsense::live::json_edge
