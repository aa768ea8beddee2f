// The joint angles' output grid on the cabin clock: a grid point is due once
// every unit the angles need has passed it (a watermark), so a unit late on
// its Ethernet path is waited for and never extrapolated; a unit lagging the
// newest sample of any unit by more than max_unit_lag_s has dropped out and
// is not waited for. The first point is the first grid multiple at or after
// the first watermark. Grid times are whole microseconds, k * period: a
// floating-point step accumulated at epoch magnitudes (1.7e9 s) drifts, by
// about 1 us per second of recording with 10 ms in a double.
#pragma once

#include <cstdint>
#include <optional>
#include <span>

namespace boomsense::pipeline {

struct OutputGridParams {
  double period_s = 0.01;        // grid step [s]
  double max_unit_lag_s = 0.25;  // a unit this far behind the newest is not waited for [s]
};

struct OutputGridState {
  bool started = false;
  int64_t next_us = 0;  // next grid time, microseconds since the epoch
};

class OutputGrid {
 public:
  explicit OutputGrid(OutputGridParams params = {});

  // The watermark: the oldest latest-sample time among `latest_s` (one per
  // unit the angles need; nullopt for a unit without samples) that lag
  // `newest_s` by at most max_unit_lag_s; nullopt when none does.
  std::optional<double> watermark(std::span<const std::optional<double>> latest_s, double newest_s) const;

  // Calls emit(t_s) for every grid time up to the watermark, in order.
  template <typename Emit>
  void advance(double watermark_s, Emit&& emit) {
    const int64_t w_us = to_us(watermark_s);
    if (!state_.started) {
      state_.next_us = first_at_or_after(w_us);
      state_.started = true;
    }
    for (; state_.next_us <= w_us; state_.next_us += period_us_) emit(static_cast<double>(state_.next_us) * 1e-6);
  }

  const OutputGridParams& params() const { return params_; }
  const OutputGridState& state() const { return state_; }
  void set_state(const OutputGridState& state) { state_ = state; }

 private:
  static int64_t to_us(double t_s);
  int64_t first_at_or_after(int64_t t_us) const;

  OutputGridParams params_;
  int64_t period_us_;
  OutputGridState state_;
};

}  // namespace boomsense::pipeline
