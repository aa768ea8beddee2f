// The frame's microsecond counter (INTERFACES section 1) is 32 bits and wraps
// after 2^32 us = 71.6 min. CounterUnwrapper extends it to 64 bits.
#pragma once

#include <cstdint>

namespace boomsense::timing {

inline constexpr int64_t kCounterRange_us = int64_t{1} << 32;

struct CounterUnwrapState {
  bool started = false;
  int64_t max_us = 0;       // largest extended value so far
  int64_t max_host_us = 0;  // host time of that sample (second overload)
};

class CounterUnwrapper {
 public:
  // Extended value of `device_us`, taken as the 64-bit value nearest to the
  // largest one seen so far (so a frame arriving slightly out of order maps
  // just before it, and a forward step of up to 35.8 min is a wrap).
  int64_t unwrap(uint32_t device_us) noexcept;

  // Same, but the number of wraps is chosen so that the device time elapsed
  // since the largest value seen best matches host_elapsed_us, the host time
  // elapsed meanwhile: right across silences of any length (hours without
  // frames), as long as the host clock runs.
  int64_t unwrap(uint32_t device_us, int64_t host_us) noexcept;

  // What unwrap() would return, without changing the state.
  int64_t peek(uint32_t device_us) const noexcept;

  bool started() const noexcept { return state_.started; }
  void reset() noexcept { state_.started = false; }
  const CounterUnwrapState& state() const noexcept { return state_; }
  void set_state(const CounterUnwrapState& state) noexcept { state_ = state; }

 private:
  CounterUnwrapState state_;
};

}  // namespace boomsense::timing
