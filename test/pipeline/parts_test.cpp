// The pipeline's named parts (estimator/pipeline): each runs N samples in
// one go and N/2 + state() / set_state() into a fresh object + N/2 with
// identical output, and does what its header says.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "boomsense/pipeline/joint_rate.hpp"
#include "boomsense/pipeline/output_grid.hpp"
#include "boomsense/pipeline/pipeline.hpp"
#include "boomsense/pipeline/stillness.hpp"
#include "boomsense/pipeline/unit_front_end.hpp"

namespace bp = boomsense::pipeline;

namespace {
constexpr double kT0 = 1.7e9;  // epoch-sized times, as the pipeline sees them

// A part's outputs for inputs [0, n) in one go, and in two halves, the second
// by a fresh part given the first's state(); `run(part, from, to)` runs one
// part over inputs [from, to) and returns its outputs.
template <typename Part, typename Run>
auto in_one_go_and_split(size_t n, const Run& run) {
  Part whole, first, second;
  auto all = run(whole, 0, n);
  auto split = run(first, 0, n / 2);
  second.set_state(first.state());
  const auto rest = run(second, n / 2, n);
  split.insert(split.end(), rest.begin(), rest.end());
  return std::pair{all, split};
}

struct SlewOut {
  double lp, accel, q1;
  bool operator==(const SlewOut&) const = default;
};
std::vector<SlewOut> run_slew(bp::JointRateEstimator& e, const std::vector<std::pair<double, double>>& in, size_t from,
                              size_t to) {
  std::vector<SlewOut> out;
  for (size_t i = from; i < to; ++i) {
    e.update(in[i].first, in[i].second);
    out.push_back({e.rate_lp_radps(), e.accel_radps2(), e.angle_rad()});
  }
  return out;
}
}  // namespace

TEST(JointRateEstimator, GivenNSamplesWhenRunInOneGoOrSplitAndRestoredThenOutputsAreIdentical) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<std::pair<double, double>> in;
  for (int i = 0; i < 2000; ++i) in.emplace_back(kT0 + i * 0.001 + (i == 900 ? 0.7 : 0.0), 0.2 + noise(rng));
  const auto [all, split] = in_one_go_and_split<bp::JointRateEstimator>(
      in.size(), [&](bp::JointRateEstimator& e, size_t from, size_t to) { return run_slew(e, in, from, to); });
  EXPECT_EQ(all, split);
}

TEST(JointRateEstimator, GivenAConstantRateThenTheLowPassSettlesAndQ1GrowsLinearly) {
  bp::JointRateEstimator e({0.02, 0.5});
  for (int i = 0; i <= 1000; ++i) e.update(kT0 + i * 0.001, 0.25);
  EXPECT_NEAR(e.rate_lp_radps(), 0.25, 1e-9);
  EXPECT_NEAR(e.accel_radps2(), 0.0, 1e-6);
  EXPECT_NEAR(e.angle_rad(), 0.25 * 1.0, 1e-6);
}

TEST(JointRateEstimator, GivenAStepLongerThanTheGapThenNothingIsIntegratedAcrossIt) {
  bp::JointRateEstimator e({0.02, 0.5});
  e.update(kT0, 1.0);
  e.update(kT0 + 0.001, 1.0);
  const double q1 = e.angle_rad();
  e.update(kT0 + 0.6, 1.0);  // 0.6 s > max_gap_s
  EXPECT_DOUBLE_EQ(e.angle_rad(), q1);
  e.update(kT0 + 0.601, 1.0);
  // (1e-6: a 1 ms step taken from epoch-sized seconds is known to ~0.2 us)
  EXPECT_NEAR(e.angle_rad(), q1 + 0.001, 1e-6) << "integration resumes after the gap";
}

TEST(JointRateEstimator, GivenARateStepThenTheLowPassReachesTwoThirdsAfterTau) {
  bp::JointRateEstimator e({0.02, 0.5});
  e.update(kT0, 0.0);
  for (int i = 1; i <= 20; ++i) e.update(kT0 + i * 0.001, 1.0);  // 20 ms = tau
  // (1 - alpha)^20 with alpha = 1/21: 1 - 0.377 = 0.623, the discrete 1 - 1/e
  EXPECT_NEAR(e.rate_lp_radps(), 1.0 - std::pow(20.0 / 21.0, 20), 1e-5);
  EXPECT_GT(e.accel_radps2(), 0.0);
}

TEST(StillnessDetector, GivenNSamplesWhenRunInOneGoOrSplitAndRestoredThenOutputsAreIdentical) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 0.02);
  std::vector<std::array<double, 3>> in;
  for (int i = 0; i < 3000; ++i) in.push_back({kT0 + i * 0.001, u(rng) * (i > 1500 ? 3 : 1), u(rng) * 10});
  const auto run = [&](bp::StillnessDetector& d, size_t a, size_t b) {
    std::vector<std::pair<bool, double>> out;
    for (size_t i = a; i < b; ++i) out.emplace_back(d.update(in[i][0], in[i][1], in[i][2]), d.state().motion_lp);
    return out;
  };
  const auto [all, split] = in_one_go_and_split<bp::StillnessDetector>(in.size(), run);
  EXPECT_EQ(all, split);
}

TEST(StillnessDetector, GivenRestThenMotionThenRestItFollowsWithItsTimeConstant) {
  const bp::StillnessParams p;  // 0.5 deg/s, 0.15 m/s^2, 0.5 s
  bp::StillnessDetector d(p);
  double t = kT0;
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(d.update(t += 0.001, 0.2 * p.rate_radps, 0.2 * p.transient_mps2));
  // WHEN it turns at twice the limit THEN it stops being at rest within about tau
  int moving_after = -1;
  for (int i = 0; i < 1000 && moving_after < 0; ++i)
    if (!d.update(t += 0.001, 2.0 * p.rate_radps, 0.0)) moving_after = i;
  EXPECT_GT(moving_after, 100);
  EXPECT_LT(moving_after, 500);
  // a transient above its limit alone keeps it moving
  for (int i = 0; i < 2000; ++i) d.update(t += 0.001, 0.0, 3.0 * p.transient_mps2);
  EXPECT_FALSE(d.at_rest());
  for (int i = 0; i < 3000; ++i) d.update(t += 0.001, 0.0, 0.0);
  EXPECT_TRUE(d.at_rest());
}

TEST(OutputGrid, GivenUnitsWhenOneLagsBeyondTheLimitThenTheWatermarkIgnoresIt) {
  const bp::OutputGrid g({0.01, 0.25});
  const std::vector<std::optional<double>> latest{kT0 + 1.0, kT0 + 0.9, std::nullopt, kT0 + 0.7};
  EXPECT_DOUBLE_EQ(*g.watermark(latest, kT0 + 1.0), kT0 + 0.9) << "0.3 s behind: dropped out";
  EXPECT_DOUBLE_EQ(*g.watermark(latest, kT0 + 0.95), kT0 + 0.7) << "0.25 s behind: still waited for";
  const std::vector<std::optional<double>> none{std::nullopt, std::nullopt};
  EXPECT_FALSE(g.watermark(none, kT0).has_value());
}

TEST(OutputGrid, GivenAWatermarkThenEveryGridPointUpToItIsEmittedOnceInOrder) {
  bp::OutputGrid g({0.01, 0.25});
  std::vector<double> out;
  g.advance(1000.004, [&](double t) { out.push_back(t); });
  EXPECT_TRUE(out.empty()) << "the first point is the first multiple at or after the first watermark";
  g.advance(1000.0301, [&](double t) { out.push_back(t); });
  ASSERT_EQ(out.size(), 3u);
  EXPECT_NEAR(out[0], 1000.01, 1e-9);
  EXPECT_NEAR(out[2], 1000.03, 1e-9);
  g.advance(1000.0302, [&](double t) { out.push_back(t); });
  EXPECT_EQ(out.size(), 3u);
}

TEST(OutputGrid, GivenNWatermarksWhenRunInOneGoOrSplitAndRestoredThenTheSameTimesAreEmitted) {
  std::vector<double> w;
  for (int i = 0; i < 5000; ++i) w.push_back(kT0 + 0.0004 + i * 0.0011);
  const auto run = [&](bp::OutputGrid& g, size_t a, size_t b) {
    std::vector<double> out;
    for (size_t i = a; i < b; ++i) g.advance(w[i], [&](double t) { out.push_back(t); });
    return out;
  };
  const auto [all, split] = in_one_go_and_split<bp::OutputGrid>(w.size(), run);
  EXPECT_EQ(all, split);
  EXPECT_GT(all.size(), 500u);
}

TEST(OutputGrid, GivenAnHourAtEpochTimesThenEveryPointIsAWholeMultipleOfThePeriod) {
  // The grid must not drift: 360000 steps of 10 ms from 1.7e9 s.
  bp::OutputGrid g({0.01, 0.25});
  int64_t n = 0, off_grid = 0;
  g.advance(kT0 + 3600.0, [&](double t) {
    ++n;
    const auto us = static_cast<int64_t>(std::llround(t * 1e6));
    if (us % 10000 != 0) ++off_grid;
  });
  EXPECT_EQ(off_grid, 0);
  EXPECT_EQ(n, 1);  // the first watermark only starts the grid
  g.advance(kT0 + 7200.0, [&](double t) {
    ++n;
    if (static_cast<int64_t>(std::llround(t * 1e6)) % 10000 != 0) ++off_grid;
  });
  EXPECT_EQ(n, 360001);
  EXPECT_EQ(off_grid, 0);
}

TEST(JointRateEstimator, GivenARateRampThenTheAccelerationSettlesOnItsSlopeWithoutTheNoise) {
  // GIVEN a rate ramping at 0.5 rad/s^2 with 0.003 rad/s of gyro noise per sample
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.003);
  bp::JointRateEstimator e({0.02, 0.5});
  double sq = 0;
  int n = 0;
  for (int i = 0; i <= 2000; ++i) {
    e.update(kT0 + i * 0.001, 0.5 * i * 0.001 + noise(rng));
    if (i > 500) {
      sq += (e.accel_radps2() - 0.5) * (e.accel_radps2() - 0.5);
      ++n;
    }
  }
  // THEN its derivative is the slope, its noise far under the bare
  // difference's (0.003 / 0.02 s = 0.15 rad/s^2 per step)
  EXPECT_LT(std::sqrt(sq / n), 0.05);
}

namespace {
// A unit's rows: 1 kHz, a slowly turning gyro and a warming sensor, device
// counter starting near its wrap, receive times with a jittered path delay.
std::vector<boomsense::protocol::RecordingRow> front_end_rows(size_t n, uint32_t serial = 101) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> jitter_us(300, 2500);
  std::vector<boomsense::protocol::RecordingRow> rows(n);
  for (size_t i = 0; i < n; ++i) {
    auto& r = rows[i];
    r.frame.serial = serial;
    r.frame.device_us = 0xFFFF0000u + static_cast<uint32_t>(i * 1000);  // wraps after 65 ms
    r.frame.accel_raw[2] = 4096;
    r.frame.accel_raw[0] = static_cast<int16_t>(100.0 * std::sin(static_cast<double>(i) * 1e-3));
    r.frame.gyro_raw[1] = static_cast<int16_t>(200 + static_cast<int>(i % 50));
    r.frame.temp_raw = static_cast<int16_t>(-2000 + static_cast<int>(i / 100));
    r.recv_time_us = static_cast<int64_t>(kT0 * 1e6) + static_cast<int64_t>(i) * 1000 + jitter_us(rng);
    r.send_time_us = r.recv_time_us - 200;
  }
  return rows;
}

struct FrontOut {
  bp::Intake intake;
  bool restarted;
  double t_s;
  double a0, a2, g1;
  bool operator==(const FrontOut&) const = default;
};
std::vector<FrontOut> run_front(bp::UnitFrontEnd& f, boomsense::calibration::CalibrationSet& cal,
                                const std::vector<boomsense::protocol::RecordingRow>& rows, size_t from, size_t to) {
  std::vector<FrontOut> out;
  for (size_t i = from; i < to; ++i) {
    const bp::IntakeResult r = f.push(rows[i], cal);
    out.push_back({r.intake, r.restarted, r.t_s, r.accel_mps2.x(), r.accel_mps2.z(), r.gyro_radps.y()});
  }
  return out;
}
}  // namespace

// The unit's calibration: biases and gains that change with temperature
// (the rows warm by 1 degC a second), so a lost temperature state shows.
boomsense::calibration::CalibrationSet warming_calibration(uint32_t serial) {
  boomsense::calibration::ImuCalibration c;
  c.serial = serial;
  c.method = "joint";
  c.min_degC = -100.0;
  c.max_degC = 100.0;
  boomsense::calibration::CalibrationKnot k0, k1;
  k0.temp_degC = -100.0;
  k0.accel_bias_mps2 = {0.1, -0.2, 0.3};
  k0.accel_gain = {1.01, 0.99, 1.0};
  k0.gyro_bias_radps = {0.01, 0.0, -0.01};
  k1.temp_degC = 100.0;
  k1.accel_bias_mps2 = {0.9, -0.2, -0.5};
  k1.accel_gain = {1.05, 0.99, 1.04};
  k1.gyro_bias_radps = {0.05, 0.02, -0.05};
  c.knots = {k0, k1};
  boomsense::calibration::CalibrationSet set;
  set.add(c);
  return set;
}

bool same_status(const bp::UnitIntakeStatus& a, const bp::UnitIntakeStatus& b) {
  return a.serial == b.serial && a.frames == b.frames && a.last_recv_us == b.last_recv_us &&
         a.temp_degC == b.temp_degC && a.clock_offset_s == b.clock_offset_s && a.clock_drift_ppm == b.clock_drift_ppm &&
         a.path_delay_s == b.path_delay_s && a.counter_restarts == b.counter_restarts;
}

TEST(UnitFrontEnd, GivenNRowsWhenRunInOneGoOrSplitAndRestoredThenOutputsAreIdentical) {
  auto rows = front_end_rows(4000);
  // Right after the cut: the last row again, an older one, one whose
  // receive clock stepped back, then the stream goes on: each is judged by
  // what the state remembers.
  const size_t cut = 2500;
  auto stepped = rows[cut];
  stepped.recv_time_us -= 5'000'000;
  stepped.frame.device_us += 500;
  rows.insert(rows.begin() + static_cast<std::ptrdiff_t>(cut), {rows[cut - 1], rows[cut - 10], stepped});
  bp::UnitFrontEndParams params;
  params.gyro_correction = Eigen::Matrix3d::Identity() * 1.01;
  auto cal_a = warming_calibration(101), cal_b = warming_calibration(101);
  bp::UnitFrontEnd whole(params);
  whole.set_path_delay(400e-6);
  const auto expected = run_front(whole, cal_a, rows, 0, rows.size());
  bp::UnitFrontEnd first(params);
  first.set_path_delay(400e-6);
  auto got = run_front(first, cal_b, rows, 0, cut);
  bp::UnitFrontEnd second(params);
  second.set_state(first.state());
  const auto rest = run_front(second, cal_b, rows, cut, rows.size());
  got.insert(got.end(), rest.begin(), rest.end());
  EXPECT_EQ(got, expected);
  EXPECT_EQ(rest[0].intake, bp::Intake::kDuplicate);
  EXPECT_EQ(rest[1].intake, bp::Intake::kOutOfOrder);
  EXPECT_EQ(rest[2].intake, bp::Intake::kRejectedTime);
  EXPECT_TRUE(same_status(second.status(), whole.status()));
  EXPECT_DOUBLE_EQ(second.status().path_delay_s, 400e-6) << "the path delay is part of the state";
  // Without the state the clock alignment and the temperature start over:
  // other times and other values.
  bp::UnitFrontEnd fresh(params);
  EXPECT_NE(run_front(fresh, cal_b, rows, cut, rows.size()), rest);
}

TEST(UnitFrontEnd, GivenAPathDelayWhenTheUnitRestartsThenTheNewAlignmentStillSubtractsIt) {
  const auto rows = front_end_rows(3000);
  boomsense::calibration::CalibrationSet cal;
  bp::UnitFrontEnd with_path, without;
  with_path.set_path_delay(400e-6);
  run_front(with_path, cal, rows, 0, 2000);
  run_front(without, cal, rows, 0, 2000);
  auto restarted = rows[2000];
  restarted.frame.device_us = 5000;  // a power cycle
  const bp::IntakeResult a = with_path.push(restarted, cal);
  const bp::IntakeResult b = without.push(restarted, cal);
  ASSERT_TRUE(a.restarted && b.restarted);
  EXPECT_NEAR(b.t_s - a.t_s, 400e-6, 1e-6) << "the restarted aligner kept the measured delay";
  EXPECT_DOUBLE_EQ(with_path.status().path_delay_s, 400e-6);
}

TEST(UnitFrontEnd, GivenARepeatedAnOlderAndARestartedRowThenEachIsNamedAndTheRestartStartsOver) {
  auto rows = front_end_rows(3000);
  boomsense::calibration::CalibrationSet cal;
  bp::UnitFrontEnd f;
  run_front(f, cal, rows, 0, 2000);
  EXPECT_EQ(f.push(rows[1999], cal).intake, bp::Intake::kDuplicate);
  EXPECT_EQ(f.push(rows[1990], cal).intake, bp::Intake::kOutOfOrder);
  // A power cycle: the counter starts near 0 while the receive time goes on.
  auto restarted = rows[2000];
  restarted.frame.device_us = 5000;
  const bp::IntakeResult r = f.push(restarted, cal);
  EXPECT_TRUE(r.restarted);
  EXPECT_EQ(r.intake, bp::Intake::kSample);
  EXPECT_EQ(f.status().counter_restarts, 1u);
  EXPECT_NEAR(r.t_s, static_cast<double>(restarted.recv_time_us) * 1e-6, 0.01) << "cabin time goes on";
  // A receive clock stepped back maps a new frame before the newest sample.
  bp::UnitFrontEnd g;
  run_front(g, cal, rows, 0, 100);
  auto stepped = rows[100];
  stepped.recv_time_us -= 5'000'000;
  const bp::IntakeResult s = g.push(stepped, cal);
  EXPECT_FALSE(s.restarted) << "the counter went on";
  EXPECT_EQ(s.intake, bp::Intake::kRejectedTime);
}
