#include "boomsense/timing/counter_unwrap.hpp"

namespace boomsense::timing {
namespace {
// Signed distance from the low 32 bits of `from` to `to`, in -2^31 .. 2^31-1.
int64_t modular_delta(int64_t from, uint32_t to) noexcept {
  const uint32_t d = to - static_cast<uint32_t>(static_cast<uint64_t>(from) & 0xFFFFFFFFu);
  return static_cast<int64_t>(static_cast<int32_t>(d));
}
}  // namespace

int64_t CounterUnwrapper::peek(uint32_t device_us) const noexcept {
  if (!state_.started) return static_cast<int64_t>(device_us);
  return state_.max_us + modular_delta(state_.max_us, device_us);
}

int64_t CounterUnwrapper::unwrap(uint32_t device_us) noexcept {
  const int64_t v = peek(device_us);
  if (!state_.started || v > state_.max_us) state_.max_us = v;
  state_.started = true;
  return v;
}

int64_t CounterUnwrapper::unwrap(uint32_t device_us, int64_t host_us) noexcept {
  if (!state_.started) {
    state_.started = true;
    state_.max_us = static_cast<int64_t>(device_us);
    state_.max_host_us = host_us;
    return state_.max_us;
  }
  // Expected extended value from the host's elapsed time; the nearest value
  // congruent to device_us modulo 2^32.
  const int64_t expected = state_.max_us + (host_us - state_.max_host_us);
  const int64_t v = expected + modular_delta(expected, device_us);
  if (v > state_.max_us) {
    state_.max_us = v;
    state_.max_host_us = host_us;
  }
  return v;
}

}  // namespace boomsense::timing
