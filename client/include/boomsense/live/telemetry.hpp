// The MQTT channel's edge (docs/mqtt.md): JSON texts of the output contract
// (estimate.hpp): angles in degrees, the tool and impact points in the base
// frame, each joint's quality as its word. Pure functions: no sockets, no
// clock (times come in the snapshot).
#pragma once

#include <string>

#include "boomsense/live/estimate.hpp"

namespace boomsense::live {

// boomsense/<crane>/pose: an empty string when the snapshot holds no
// estimate yet (nothing is published then).
std::string pose_payload(const Snapshot& s);
// boomsense/<crane>/impact: one event.
std::string impact_payload(const ImpactEstimate& i);
// boomsense/<crane>/units: every unit's rate, losses, temperature, clock, rest.
std::string units_payload(const Snapshot& s);

}  // namespace boomsense::live
