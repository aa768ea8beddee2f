#include "boomsense/impacts/locator_types.hpp"

#include "locator_internal.hpp"

namespace boomsense::impacts {

using namespace detail;  // the locators' shared helpers (locator_internal.hpp)

PerSpan path_shares(int span, double position, int unit) {
  PerSpan c{};
  if (unit <= span) {
    c[static_cast<size_t>(span - 1)] = position;
    for (int j = unit; j < span; ++j) c[static_cast<size_t>(j - 1)] = 1.0;
  } else {
    c[static_cast<size_t>(span - 1)] = 1.0 - position;
    for (int j = span + 1; j < unit; ++j) c[static_cast<size_t>(j - 1)] = 1.0;
  }
  return c;
}

double BoomArc::span_length_m(int span) const { return unit_arc_m[ui(span + 1)] - unit_arc_m[ui(span)]; }

double BoomArc::arc_of(int span, double position) const {
  return unit_arc_m[ui(span)] + position * span_length_m(span);
}

void BoomArc::span_of(double arc_m, int& span, double& position) const {
  span = kSpanCount;
  for (int k = 1; k <= kSpanCount; ++k) {
    if (arc_m <= unit_arc_m[ui(k + 1)]) {
      span = k;
      break;
    }
  }
  position = std::clamp((arc_m - unit_arc_m[ui(span)]) / span_length_m(span), 0.0, 1.0);
}

}  // namespace boomsense::impacts
