// What every impact locator speaks (locator.hpp says how they differ):
// spans and positions of INTERFACES section 4, the boom's arc lengths, a
// location, a calibration strike, the travel model's path shares.
#pragma once

#include <array>
#include <vector>

#include "boomsense/impacts/event.hpp"

namespace boomsense::impacts {

inline constexpr int kSpanCount = kUnitCount - 1;
using PerSpan = std::array<double, kSpanCount>;

// Arc length of each unit along the boom centre line from unit 1 (m),
// strictly increasing from unit 1 to unit 6 (for reporting positions in
// metres and in the base frame).
struct BoomArc {
  PerUnit unit_arc_m{};
  double span_length_m(int span) const;            // span 1..5
  double arc_of(int span, double position) const;  // -> arc (m)
  void span_of(double arc_m, int& span, double& position) const;
};

struct ImpactLocation {
  bool located = false;       // false: rejected (not an impact) or not locatable
  int span = 0;               // 1..5
  double position = 0;        // 0..1 within the span
  double cost = 0;            // WaveModel: Huber cost per detecting unit at the solution (1 is one sigma)
  double model_position = 0;  // WaveModel: the position the travel/attenuation model gave, before refinement
};

// What a locator knows of the crane at the event beyond the event itself.
struct LocatorContext {
  double span2_scale = 1.0;  // span 2's travel time over the calibration's (the telescope's extension)
};

// A calibration strike: an event paired with the reference (span, position).
struct CalibrationStrike {
  ImpactEvent event;
  int span = 0;
  double position = 0;
  int series = 0;             // strikes of one series share the crane's pose (leave-one-series-out)
  double span2_length_m = 0;  // span 2's length from the ECU's extension; 0: not known
};

// Coefficients c_j(k, p, u) of the travel model: the share of span j on the
// path from (k, p) to unit u (exposed for the tests).
PerSpan path_shares(int span, double position, int unit);

}  // namespace boomsense::impacts
