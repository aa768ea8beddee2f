#include "boomsense/impacts/span2_tracker.hpp"

#include "locator_internal.hpp"

namespace boomsense::impacts {

using namespace detail;  // the locators' shared helpers (locator_internal.hpp)

Span2Tracker::Span2Tracker(double reference_travel_s, int window)
    : reference_s_(reference_travel_s), window_(std::max(window, 1)) {}

void Span2Tracker::observe(double travel_s) {
  if (!std::isfinite(travel_s) || travel_s <= 0) return;
  state_.recent.push_back(travel_s);
  if (static_cast<int>(state_.recent.size()) > window_) state_.recent.erase(state_.recent.begin());
  ++state_.count;
}

double Span2Tracker::scale() const {
  if (state_.recent.empty() || !(reference_s_ > 0)) return 1.0;
  // The telescope's stroke is about 1.5 m on a 1.8 m span: scales outside
  // 0.4..2.5 are picks, not extensions.
  return std::clamp(median(state_.recent) / reference_s_, 0.4, 2.5);
}

}  // namespace boomsense::impacts
