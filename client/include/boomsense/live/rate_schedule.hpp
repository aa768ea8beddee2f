// A rate that keeps its phase (the page's and MQTT's updates, the pose on
// CAN): due every period; a late turn does not slow the rate, and after a
// stall of a whole period or more it restarts from now instead of catching
// up in a burst. Time is an argument (monotonic us).
#pragma once

#include <cstdint>

namespace boomsense::live {

class RateSchedule {
 public:
  explicit RateSchedule(int64_t period_us) : period_us_(period_us) {}

  // The first call is due; then every period_us after it.
  bool due(int64_t now_us) const { return !started_ || now_us >= next_us_; }
  // After a due turn: the next one a period after the last due time, or a
  // period from now when that has passed already.
  void advance(int64_t now_us) {
    next_us_ = started_ ? next_us_ + period_us_ : now_us + period_us_;
    started_ = true;
    if (next_us_ <= now_us) next_us_ = now_us + period_us_;
  }
  // due() and, if so, advance(): whether this turn sends.
  bool take(int64_t now_us) {
    if (!due(now_us)) return false;
    advance(now_us);
    return true;
  }
  int64_t period_us() const { return period_us_; }

 private:
  int64_t period_us_;
  int64_t next_us_ = 0;
  bool started_ = false;
};

}  // namespace boomsense::live
