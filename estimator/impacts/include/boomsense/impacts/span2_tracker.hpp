// Span 2's travel time while the crane works (the telescope's extension).
#pragma once

#include <vector>

namespace boomsense::impacts {

struct Span2TrackerState {
  std::vector<double> recent;  // the latest travel times, oldest first
  int count = 0;               // observed so far
};

// Tracks span 2's travel time (the telescope's extension) from the events
// that cross span 2 whole; its scale goes into LocatorContext. Without such
// events it stays at the calibration's (1).
class Span2Tracker {
 public:
  explicit Span2Tracker(double reference_travel_s = 0, int window = 5);
  void observe(double travel_s);
  double scale() const;
  int observations() const { return state_.count; }
  const Span2TrackerState& state() const { return state_; }
  void set_state(const Span2TrackerState& state) { state_ = state; }

 private:
  double reference_s_;
  int window_;
  Span2TrackerState state_;
};

}  // namespace boomsense::impacts
