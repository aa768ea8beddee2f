// The minimum delay of a network path, which the lower envelope cannot see
// (clock_aligner.hpp), from request/reply round trips with the server: the
// client's `ping` on each server's TCP command channel. Queueing only adds
// delay, so the fastest exchange in a window is the least disturbed one and
// half its round trip estimates the one-way minimum delay, assuming a
// symmetric path (the clock filter of NTP, RFC 5905 section 10, on round
// trips alone). Both times are on the client's clock; the server's time is
// not needed.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace boomsense::timing {

class PathDelayEstimator {
 public:
  // Exchanges older than window_s before the newest are forgotten, so a path
  // that got slower for good (a route change) is followed. [s]
  explicit PathDelayEstimator(double window_s = 600.0) : window_us_(static_cast<int64_t>(window_s * 1e6)) {}

  // One exchange: request sent at sent_us, reply read at received_us
  // (microseconds on the client's clock). A negative round trip (the clock
  // stepped) is refused: false.
  bool push(int64_t sent_us, int64_t received_us);

  // Half the smallest round trip in the window [s]; nullopt before any exchange.
  std::optional<double> one_way_min_delay_s() const;

 private:
  struct Kept {
    int64_t received_us;
    int64_t round_trip_us;
  };
  int64_t window_us_;
  std::deque<Kept> kept_;  // increasing round trip from the front: the front is the best
};

}  // namespace boomsense::timing
