// The --live terminal's edge: a Snapshot as lines of text (degrees,
// milliseconds) without ANSI codes; TerminalView redraws them.
#pragma once

#include <string>
#include <vector>

#include "boomsense/live/estimate.hpp"

namespace boomsense::live {

std::vector<std::string> render_terminal(const Snapshot& s);

}  // namespace boomsense::live
