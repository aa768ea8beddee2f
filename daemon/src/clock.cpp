#include "boomsense/daemon/clock.hpp"

#include <ctime>

namespace boomsense::daemon {
namespace {
int64_t read_us(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}
}  // namespace

int64_t SystemClock::realtime_us() const { return read_us(CLOCK_REALTIME); }
int64_t SystemClock::monotonic_us() const { return read_us(CLOCK_MONOTONIC); }

}  // namespace boomsense::daemon
