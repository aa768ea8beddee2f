// Clock interface of the daemons: libraries take time from here (or as an
// argument), so tests can drive time; only main() builds a SystemClock.
#pragma once

#include <cstdint>

namespace boomsense::daemon {

class Clock {
 public:
  virtual ~Clock() = default;
  // CLOCK_REALTIME, microseconds since the Unix epoch (UTC stamps).
  virtual int64_t realtime_us() const = 0;
  // CLOCK_MONOTONIC, microseconds (timeouts, rates, "last second").
  virtual int64_t monotonic_us() const = 0;
};

class SystemClock final : public Clock {
 public:
  int64_t realtime_us() const override;
  int64_t monotonic_us() const override;
};

// A clock the test sets by hand.
class ManualClock final : public Clock {
 public:
  int64_t realtime_us() const override { return realtime_us_; }
  int64_t monotonic_us() const override { return monotonic_us_; }
  void set(int64_t realtime_us, int64_t monotonic_us) {
    realtime_us_ = realtime_us;
    monotonic_us_ = monotonic_us;
  }
  void advance_us(int64_t dt_us) {
    realtime_us_ += dt_us;
    monotonic_us_ += dt_us;
  }

 private:
  int64_t realtime_us_ = 1'700'000'000'000'000;
  int64_t monotonic_us_ = 1'000'000;
};

}  // namespace boomsense::daemon
