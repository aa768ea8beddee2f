#include "boomsense/timing/clock_aligner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "synthetic_clock.hpp"

namespace bt = boomsense::timing;
namespace syn = boomsense::timing::synthetic;

namespace {
struct Errors {
  double max_abs_us = 0.0;
  double rms_us = 0.0;
};

// Error of the estimated cabin times against the truth, from `skip_s` of
// device time on (the estimator's warm-up).
Errors errors_after(const std::vector<syn::ClockSample>& samples, const std::vector<int64_t>& est, double skip_s) {
  Errors e;
  double sum_sq = 0.0;
  size_t n = 0;
  const double start_us = samples.front().true_us;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].true_us - start_us < skip_s * 1e6) continue;
    const double err = static_cast<double>(est[i]) - samples[i].true_us;
    e.max_abs_us = std::max(e.max_abs_us, std::abs(err));
    sum_sq += err * err;
    ++n;
  }
  e.rms_us = std::sqrt(sum_sq / static_cast<double>(n));
  return e;
}

std::vector<int64_t> run_online(const std::vector<syn::ClockSample>& samples, bt::ClockAligner& a) {
  std::vector<int64_t> est;
  est.reserve(samples.size());
  for (const auto& s : samples) est.push_back(a.push(s.device_us, s.recv_us));
  return est;
}

// The aligner's parameters for a scenario: its path's minimum delay known,
// as the client knows it from its path measurement.
bt::ClockAlignerParams params_for(const syn::ClockScenario& sc) {
  bt::ClockAlignerParams p;
  p.min_delay_s = sc.min_delay_s;
  return p;
}
}  // namespace

TEST(LowerEnvelope, PointsOnALinePlusPositiveNoiseGiveThatLineExactly) {
  std::mt19937 rng(5);
  std::exponential_distribution<double> noise(1.0 / 300.0);
  std::vector<bt::EnvelopePoint> pts;
  for (int i = 0; i < 100; ++i) {
    const double x = i * 0.5;
    const double on_line = 120.0 + 42.0 * x;
    pts.push_back({x, on_line + (i % 10 == 3 ? 0.0 : noise(rng))});  // every 10th exactly on the line
  }
  const bt::EnvelopeLine line = bt::fit_lower_envelope(pts, 25.0, 0.0, 1000.0);
  EXPECT_NEAR(line.b_ppm, 42.0, 1e-9);
  EXPECT_NEAR(line.a_us, 120.0, 1e-6);
  for (const auto& p : pts) EXPECT_GE(p.r_us - (line.a_us + line.b_ppm * p.x_s), -1e-6);
}

TEST(LowerEnvelope, SinglePointUsesFallbackSlopeAndExcessiveSlopeIsClampedBelowAllPoints) {
  const std::vector<bt::EnvelopePoint> one = {{2.0, 10.0}};
  const bt::EnvelopeLine l1 = bt::fit_lower_envelope(one, 2.0, 5.0, 1000.0);
  EXPECT_DOUBLE_EQ(l1.b_ppm, 5.0);
  EXPECT_DOUBLE_EQ(l1.a_us + l1.b_ppm * 2.0, 10.0);
  const std::vector<bt::EnvelopePoint> steep = {{0.0, 0.0}, {1.0, 5000.0}};
  const bt::EnvelopeLine l2 = bt::fit_lower_envelope(steep, 0.5, 0.0, 1000.0);
  EXPECT_DOUBLE_EQ(l2.b_ppm, 1000.0);
  EXPECT_LE(l2.a_us, 0.0);
  EXPECT_LE(l2.a_us + 1000.0, 5000.0);
}

TEST(ClockAligner, GivenDriftWrapJitterAndBurstsWhenAlignedOnlineThenErrorStaysBelow200us) {
  syn::ClockScenario sc;
  sc.duration_s = 300.0;  // the counter wraps at 120 s
  sc.seed = 21;
  const auto samples = syn::generate(sc);
  bt::ClockAligner a(params_for(sc));
  const auto est = run_online(samples, a);
  const Errors e = errors_after(samples, est, 10.0);
  EXPECT_LT(e.max_abs_us, 200.0);
  EXPECT_LT(e.rms_us, 50.0);
  // The crystal's drift wanders with temperature: compare with its value in
  // the middle of the last window.
  const double local_drift_ppm =
      sc.drift_ppm + sc.drift_swing_ppm * std::sin(2.0 * M_PI * (sc.duration_s - 30.0) / sc.drift_period_s);
  EXPECT_NEAR(a.estimate().drift_ppm, local_drift_ppm, 1.0);
  EXPECT_EQ(a.resets(), 0u);
  // The raw receive time is off by the jitter and bursts: much worse.
  std::vector<int64_t> raw;
  for (const auto& s : samples) raw.push_back(s.recv_us - static_cast<int64_t>(sc.min_delay_s * 1e6));
  EXPECT_GT(errors_after(samples, raw, 10.0).max_abs_us, 2000.0);
}

TEST(ClockAligner, OfflineCentredWindowIsAtLeastAsGoodAsOnline) {
  syn::ClockScenario sc;
  sc.duration_s = 300.0;
  sc.seed = 22;
  const auto samples = syn::generate(sc);
  const bt::ClockAlignerParams p = params_for(sc);
  std::vector<uint32_t> dev;
  std::vector<int64_t> recv;
  for (const auto& s : samples) {
    dev.push_back(s.device_us);
    recv.push_back(s.recv_us);
  }
  const auto offline = bt::align_offline(dev, recv, p);
  bt::ClockAligner a(p);
  const auto online = run_online(samples, a);
  const Errors eoff = errors_after(samples, offline, 0.0);
  const Errors eon = errors_after(samples, online, 10.0);
  EXPECT_LT(eoff.max_abs_us, 200.0);  // from the very first sample
  EXPECT_LE(eoff.rms_us, eon.rms_us + 1.0);
}

TEST(ClockAligner, GivenAUnitPowerCycleWhenItsCounterRestartsThenTheEstimateRestartsAndRecovers) {
  syn::ClockScenario sc;
  sc.duration_s = 120.0;
  sc.reset_at_s = 60.0;
  sc.seed = 23;
  const auto samples = syn::generate(sc);
  bt::ClockAligner a(params_for(sc));
  const auto est = run_online(samples, a);
  EXPECT_EQ(a.resets(), 1u);
  double max_late_us = 0.0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const double t_s = (samples[i].true_us - samples.front().true_us) * 1e-6;
    if (t_s > 70.0) max_late_us = std::max(max_late_us, std::abs(static_cast<double>(est[i]) - samples[i].true_us));
  }
  EXPECT_LT(max_late_us, 200.0);
}

TEST(ClockAligner, SilentMinimumDelayOnlyShiftsAllUnitsAlike) {
  // Two units on the same path, min_delay unknown (0): both are late by the
  // same d_min, so their mutual alignment error stays small.
  syn::ClockScenario a_sc, b_sc;
  a_sc.duration_s = b_sc.duration_s = 120.0;
  a_sc.seed = 31;
  b_sc.seed = 32;
  b_sc.drift_ppm = -20.0;
  b_sc.power_on_counter_us = 5000000;
  const auto sa = syn::generate(a_sc);
  const auto sb = syn::generate(b_sc);
  bt::ClockAligner a, b;
  const auto ea = run_online(sa, a);
  const auto eb = run_online(sb, b);
  double mean_a = 0, mean_b = 0;
  for (size_t i = 0; i < sa.size(); ++i) mean_a += static_cast<double>(ea[i]) - sa[i].true_us;
  for (size_t i = 0; i < sb.size(); ++i) mean_b += static_cast<double>(eb[i]) - sb[i].true_us;
  mean_a /= static_cast<double>(sa.size());
  mean_b /= static_cast<double>(sb.size());
  EXPECT_NEAR(mean_a, a_sc.min_delay_s * 1e6, 100.0);
  EXPECT_NEAR(mean_a - mean_b, 0.0, 100.0);
}

TEST(ClockAligner, LowRateStreamAlignsToo) {
  syn::ClockScenario sc;
  sc.rate_hz = 50.0;
  sc.duration_s = 600.0;
  sc.seed = 24;
  sc.burst_rate_hz = 1.0 / 60.0;
  const auto samples = syn::generate(sc);
  bt::ClockAlignerParams p = params_for(sc);
  p.bin_s = 2.0;  // 100 samples per bin at 50 Hz
  p.window_s = 120.0;
  bt::ClockAligner a(p);
  const auto est = run_online(samples, a);
  EXPECT_LT(errors_after(samples, est, 30.0).max_abs_us, 200.0);
}

TEST(ClockAligner, MapAgreesWithPushForTheSameCounterValue) {
  bt::ClockAligner a;
  int64_t last = 0;
  for (uint32_t k = 0; k < 5000; ++k) last = a.push(1000u * k, 1700000000000000 + 1000 * static_cast<int64_t>(k) + 900);
  EXPECT_EQ(a.map(1000u * 4999), last);
  EXPECT_EQ(a.map(1000u * 5000) - last, 1000);
}

TEST(ClockAligner, GivenAMinimumDelaySetMidStreamThenLaterSamplesAreMappedThatMuchEarlier) {
  // Identical pairs for two aligners; one learns its path's 500 us minimum
  // delay half way (a `# path` line of the recording).
  bt::ClockAligner plain, told;
  int64_t a = 0, b = 0;
  for (uint32_t k = 0; k < 3000; ++k) {
    if (k == 1500) told.set_min_delay_s(0.0005);
    const int64_t recv = 1700000000000000 + 1000 * static_cast<int64_t>(k) + 700;
    a = plain.push(1000u * k, recv);
    b = told.push(1000u * k, recv);
    if (k == 1499) {
      ASSERT_EQ(a, b);
    }
  }
  EXPECT_EQ(a - b, 500);
}

TEST(ClockAligner, CopyIsTheStateHalfRunPlusCopyGivesIdenticalOutput) {
  syn::ClockScenario sc;
  sc.duration_s = 40.0;
  sc.seed = 51;
  const auto samples = syn::generate(sc);
  bt::ClockAligner whole;
  std::vector<int64_t> a;
  for (const auto& s : samples) a.push_back(whole.push(s.device_us, s.recv_us));
  bt::ClockAligner first;
  std::vector<int64_t> b;
  const size_t half = samples.size() / 2;
  for (size_t i = 0; i < half; ++i) b.push_back(first.push(samples[i].device_us, samples[i].recv_us));
  bt::ClockAligner resumed = first;  // saved and restored state
  for (size_t i = half; i < samples.size(); ++i) b.push_back(resumed.push(samples[i].device_us, samples[i].recv_us));
  EXPECT_EQ(a, b);
}
