// Synthetic (device counter, receive time) pairs with a known truth, for the
// timing tests and bench/timing: a crystal off by tens of ppm that wanders
// with temperature, a power-on counter value that wraps during the run,
// a path delay of a fixed minimum, USB polling, exponential jitter, bursts of
// congestion, rare large outliers and lost frames.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace boomsense::timing::synthetic {

struct ClockScenario {
  double rate_hz = 1000.0;
  double duration_s = 600.0;
  double drift_ppm = 35.0;       // device slow by this: cabin = (1 + s) device
  double drift_swing_ppm = 3.0;  // temperature-driven wander, amplitude
  double drift_period_s = 1800.0;
  uint32_t power_on_counter_us = 4294967295u - 120000000u;  // wraps after 2 min
  int64_t t0_us = 1700000000000000;                         // cabin time of the first sample
  double min_delay_s = 0.0008;                              // constant path delay
  double usb_poll_s = 0.001;                                // USB polling: uniform 0..poll
  double jitter_mean_s = 0.0003;                            // server + network, exponential
  double burst_rate_hz = 1.0 / 30.0;                        // congestion bursts
  double burst_max_duration_s = 3.0;
  double burst_max_extra_s = 0.05;
  double outlier_prob = 0.001;
  double outlier_max_s = 0.2;
  double loss_prob = 0.001;
  double reset_at_s = -1.0;  // >= 0: the unit power-cycles then (counter restarts near 0)
  uint32_t seed = 1;
};

struct ClockSample {
  uint32_t device_us = 0;
  int64_t recv_us = 0;
  double true_us = 0.0;  // cabin time the sample was taken
};

// Samples in arrival (receive time) order.
inline std::vector<ClockSample> generate(const ClockScenario& sc) {
  std::mt19937_64 rng(sc.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::exponential_distribution<double> jitter(1.0 / sc.jitter_mean_s);
  const double period_s = 1.0 / sc.rate_hz;
  const auto n = static_cast<size_t>(sc.duration_s * sc.rate_hz);

  // Bursts on the true time axis.
  struct Burst {
    double start_s, end_s, level_s;
  };
  std::vector<Burst> bursts;
  std::exponential_distribution<double> gap(sc.burst_rate_hz > 0 ? sc.burst_rate_hz : 1e-9);
  for (double t = gap(rng); t < sc.duration_s; t += gap(rng)) {
    const double d = 0.2 + uni(rng) * (sc.burst_max_duration_s - 0.2);
    bursts.push_back({t, t + d, 0.002 + uni(rng) * (sc.burst_max_extra_s - 0.002)});
  }

  std::vector<ClockSample> out;
  out.reserve(n);
  uint64_t device_base = sc.power_on_counter_us;
  double x_base_s = 0.0;  // device time of the last power-on, relative to start
  bool was_reset = false;
  for (size_t k = 0; k < n; ++k) {
    const double x_s = static_cast<double>(k) * period_s;  // device elapsed since start (1 kHz on its crystal)
    // Cabin time of device time x: t = t0 + x + s0 x + swing P/(2 pi) (1 - cos(2 pi x / P)).
    const double w = 2.0 * M_PI / sc.drift_period_s;
    const double true_s = x_s + 1e-6 * (sc.drift_ppm * x_s + sc.drift_swing_ppm / w * (1.0 - std::cos(w * x_s)));
    if (sc.reset_at_s >= 0.0 && !was_reset && x_s >= sc.reset_at_s) {
      was_reset = true;
      device_base = 1234;  // a few us after power-on
      x_base_s = x_s;
    }
    const auto device = static_cast<uint32_t>(
        (device_base + static_cast<uint64_t>(std::llround((x_s - x_base_s) * 1e6))) & 0xFFFFFFFFu);
    if (uni(rng) < sc.loss_prob) continue;
    double delay_s = sc.min_delay_s + uni(rng) * sc.usb_poll_s + jitter(rng);
    for (const Burst& b : bursts)
      if (true_s >= b.start_s && true_s < b.end_s) delay_s += b.level_s * (0.5 + 0.5 * uni(rng));
    if (uni(rng) < sc.outlier_prob) delay_s += uni(rng) * sc.outlier_max_s;
    ClockSample s;
    s.device_us = device;
    s.true_us = static_cast<double>(sc.t0_us) + true_s * 1e6;
    s.recv_us = sc.t0_us + static_cast<int64_t>(std::llround((true_s + delay_s) * 1e6));
    out.push_back(s);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const ClockSample& a, const ClockSample& b) { return a.recv_us < b.recv_us; });
  return out;
}

}  // namespace boomsense::timing::synthetic
