// Alignment error of device-clock -> cabin-clock methods against synthetic
// truth. Run: build/<dir>/bench/timing/bench_timing_alignment [--quick]
// Prints a Markdown table (errors in ms) for docs/performance.md.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "boomsense/timing/clock_aligner.hpp"
#include "boomsense/timing/error_stats.hpp"
#include "synthetic_clock.hpp"

namespace bt = boomsense::timing;
namespace syn = boomsense::timing::synthetic;

namespace {

struct Scenario {
  std::string name;
  syn::ClockScenario clock;
  bt::ClockAlignerParams params;
};

// The design document's method (section 3.3.5): stretch each unit's device
// stamps linearly onto the first and last receive stamps.
std::vector<int64_t> linear_stretch(const std::vector<syn::ClockSample>& s, double min_delay_s) {
  bt::CounterUnwrapper u;
  std::vector<int64_t> ext;
  for (const auto& x : s) ext.push_back(u.unwrap(x.device_us, x.recv_us));
  const double d0 = static_cast<double>(ext.front());
  const double d1 = static_cast<double>(ext.back());
  const double h0 = static_cast<double>(s.front().recv_us);
  const double h1 = static_cast<double>(s.back().recv_us);
  std::vector<int64_t> out;
  for (size_t i = 0; i < s.size(); ++i)
    out.push_back(std::llround(h0 + (static_cast<double>(ext[i]) - d0) * (h1 - h0) / (d1 - d0) - min_delay_s * 1e6));
  return out;
}

bt::ErrorStats stats_ms(const std::vector<syn::ClockSample>& s, const std::vector<int64_t>& est, double from_s,
                        double to_s) {
  std::vector<double> e;
  const double t0 = s.front().true_us;
  for (size_t i = 0; i < s.size(); ++i) {
    const double t = (s[i].true_us - t0) * 1e-6;
    if (t >= from_s && t < to_s) e.push_back((static_cast<double>(est[i]) - s[i].true_us) * 1e-3);
  }
  return bt::compute_error_stats(e);
}

// Time of the last sample off by more than 0.2 ms within the first minute
// (the warm-up), in seconds since the start; 0 if none.
double settle_s(const std::vector<syn::ClockSample>& s, const std::vector<int64_t>& est) {
  double last = 0.0;
  const double t0 = s.front().true_us;
  for (size_t i = 0; i < s.size(); ++i) {
    const double t = (s[i].true_us - t0) * 1e-6;
    if (t > 60.0) break;
    if (std::abs(static_cast<double>(est[i]) - s[i].true_us) > 200.0) last = t;
  }
  return last;
}

void row(const char* scenario, const char* method, const bt::ErrorStats& st, const bt::ErrorStats& warm,
         double settle) {
  std::printf("| %s | %s | %.4f | %.4f | %.4f | %.4f | %.3f | %.2f |\n", scenario, method, st.mean, st.rmse, st.abs_p99,
              st.max_abs, warm.max_abs, settle);
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const double hour_s = quick ? 600.0 : 3600.0;
  std::vector<Scenario> scenarios;
  // Each scenario an hour (10 min with --quick) of the nominal stream with
  // what `vary` changes.
  const auto add = [&](const char* name, auto vary) {
    Scenario s{name, {}, {}};
    s.clock.duration_s = hour_s;
    vary(s.clock, s.params);
    scenarios.push_back(s);
  };
  using Clk = syn::ClockScenario;
  using Par = bt::ClockAlignerParams;
  add("nominal 1 kHz, 1 h, wrap at 2 min", [](Clk&, Par&) {});
  add("bad network (2 ms jitter, bursts to 200 ms every 10 s, 1% outliers)", [](Clk& c, Par&) {
    c.jitter_mean_s = 0.002;
    c.burst_rate_hz = 0.1;
    c.burst_max_extra_s = 0.2;
    c.outlier_prob = 0.01;
    c.seed = 2;
  });
  add("fast thermal wander (50 +- 10 ppm, 10 min period)", [](Clk& c, Par&) {
    c.drift_ppm = 50.0;
    c.drift_swing_ppm = 10.0;
    c.drift_period_s = 600.0;
    c.seed = 3;
  });
  add("power cycle at 30% of the run", [&](Clk& c, Par&) {
    c.reset_at_s = 0.3 * hour_s;
    c.seed = 4;
  });
  add("100 Hz stream, bin 1 s, window 120 s", [](Clk& c, Par& p) {
    c.rate_hz = 100.0;
    c.seed = 5;
    p.bin_s = 1.0;
    p.window_s = 120.0;
  });

  std::printf(
      "| scenario | method | mean | RMSE | p99 abs | max abs | max abs first 10 s | within 0.2 ms after (s) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  double worst_online_max_ms = 0.0;
  double worst_offline_max_ms = 0.0;
  double online_ns_per_sample = 0.0;
  size_t total_samples = 0;
  for (Scenario& sc : scenarios) {
    sc.params.min_delay_s = sc.clock.min_delay_s;  // the constant delay is known (measured once)
    const auto samples = syn::generate(sc.clock);
    const double end_s = sc.clock.duration_s + 1.0;
    const double skip_s = 10.0;
    const double reset_s = sc.clock.reset_at_s;

    bt::ClockAligner aligner(sc.params);
    std::vector<int64_t> online;
    online.reserve(samples.size());
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& s : samples) online.push_back(aligner.push(s.device_us, s.recv_us));
    const auto t1 = std::chrono::steady_clock::now();
    online_ns_per_sample += static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
    total_samples += samples.size();

    std::vector<uint32_t> dev;
    std::vector<int64_t> recv;
    for (const auto& s : samples) {
      dev.push_back(s.device_us);
      recv.push_back(s.recv_us);
    }
    const auto offline = bt::align_offline(dev, recv, sc.params);
    std::vector<int64_t> raw;
    for (const auto& s : samples) raw.push_back(s.recv_us - std::llround(sc.clock.min_delay_s * 1e6));
    const auto stretch = linear_stretch(samples, sc.clock.min_delay_s);

    // Steady state excludes the warm-up and, after a power cycle, the time to
    // detect it (reset_after_s at most) plus another warm-up.
    const auto steady = [&](const std::vector<int64_t>& est) {
      if (reset_s < 0) return stats_ms(samples, est, skip_s, end_s);
      std::vector<double> e;
      const double t0s = samples.front().true_us;
      for (size_t i = 0; i < samples.size(); ++i) {
        const double t = (samples[i].true_us - t0s) * 1e-6;
        if (t >= skip_s && (t < reset_s || t >= reset_s + skip_s))
          e.push_back((static_cast<double>(est[i]) - samples[i].true_us) * 1e-3);
      }
      return bt::compute_error_stats(e);
    };
    const auto online_st = steady(online);
    const auto offline_st = steady(offline);
    row(sc.name.c_str(), "online lower envelope", online_st, stats_ms(samples, online, 0, skip_s),
        settle_s(samples, online));
    row(sc.name.c_str(), "offline lower envelope", offline_st, stats_ms(samples, offline, 0, skip_s),
        settle_s(samples, offline));
    row(sc.name.c_str(), "raw receive time", steady(raw), stats_ms(samples, raw, 0, skip_s), settle_s(samples, raw));
    if (reset_s < 0)
      row(sc.name.c_str(), "linear stretch (design doc)", steady(stretch), stats_ms(samples, stretch, 0, skip_s),
          settle_s(samples, stretch));
    worst_online_max_ms = std::max(worst_online_max_ms, online_st.max_abs);
    worst_offline_max_ms = std::max(worst_offline_max_ms, offline_st.max_abs);
    std::fprintf(stderr, "%s: %zu samples, online resets %llu, final drift estimate %.2f ppm\n", sc.name.c_str(),
                 samples.size(), static_cast<unsigned long long>(aligner.resets()), aligner.estimate().drift_ppm);
  }
  std::printf("\nworst steady-state max |error|: online %.4f ms, offline %.4f ms (goal <= 0.2 ms)\n",
              worst_online_max_ms, worst_offline_max_ms);
  std::printf("online aligner cost: %.0f ns per sample\n\n", online_ns_per_sample / static_cast<double>(total_samples));
  return worst_online_max_ms <= 0.2 ? 0 : 1;
}
