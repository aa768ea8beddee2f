// The live page's edge: a Snapshot as the one JSON object of an SSE `data:`
// (client/web/index.html reads it): angles in degrees, times in
// milliseconds, the boom and the impacts in the side view the page draws
// (radial distance from the slew axis, height: the base frame turned by -q1
// about z). Pure: no sockets.
#pragma once

#include <string>

#include "boomsense/live/estimate.hpp"

namespace boomsense::live {

std::string page_payload(const Snapshot& s);

}  // namespace boomsense::live
