#include "boomsense/timing/path_delay.hpp"

namespace boomsense::timing {

bool PathDelayEstimator::push(int64_t sent_us, int64_t received_us) {
  const int64_t round_trip = received_us - sent_us;
  if (round_trip < 0) return false;
  // A monotone deque: an exchange older and slower than a newer one can
  // never again be the best in the window.
  while (!kept_.empty() && kept_.back().round_trip_us >= round_trip) kept_.pop_back();
  kept_.push_back({received_us, round_trip});
  while (kept_.front().received_us < received_us - window_us_) kept_.pop_front();
  return true;
}

std::optional<double> PathDelayEstimator::one_way_min_delay_s() const {
  if (kept_.empty()) return std::nullopt;
  return 0.5 * static_cast<double>(kept_.front().round_trip_us) * 1e-6;
}

}  // namespace boomsense::timing
