#include "boomsense/report/evaluation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace br = boomsense::report;
using boomsense::crane::JointState;
using boomsense::crane::Kinematics;

namespace {

JointState q_default(double) { return JointState{}; }

}  // namespace

TEST(PairByTime, GivenCrossingCandidatesWhenPairedThenBothStrikesGetAnEvent) {
  // Nearest-first would give the event at 0.03 to the strike at 0.04 and
  // leave the strike at 0 alone; the maximum matching pairs both.
  const auto p = br::pair_by_time({0.0, 0.04}, {0.03, 0.07}, 0.05);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0], 0);
  EXPECT_EQ(p[1], 1);
}

TEST(PairByTime, GivenEventsOutsideToleranceWhenPairedThenStrikeIsMissed) {
  const auto p = br::pair_by_time({10.0, 20.0}, {10.051, 19.96}, 0.05);
  EXPECT_EQ(p[0], -1);
  EXPECT_EQ(p[1], 1);
}

TEST(PairByTime, GivenOneEventBetweenTwoStrikesThenOnlyTheNearerStrikeGetsIt) {
  const auto p = br::pair_by_time({1.0, 1.06}, {1.04}, 0.05);
  EXPECT_EQ(p[0], -1);
  EXPECT_EQ(p[1], 0);
}

TEST(PairByTime, GivenUnsortedTimesThenThrows) {
  EXPECT_THROW(br::pair_by_time({2.0, 1.0}, {1.0}, 0.05), std::invalid_argument);
}

TEST(EvaluateImpacts, GivenHandMadeStrikesThenConfusionMatrixRightSpanAndMaeAreExact) {
  // Strikes (span, position) and events 10 ms later.
  const std::vector<br::ReferenceStrike> strikes{{1.0, 1, 0.5}, {2.0, 2, 0.2}, {3.0, 2, 0.9}, {4.0, 3, 0.5}};
  const std::vector<br::ImpactEvent> events{
      {1.01, 1, 1, 0.7, 50}, {2.01, 1, 1, 0.9, 50}, {3.01, 2, 2, 0.8, 50}, {4.01, 4, 4, 0.1, 50}};
  const Kinematics kin;
  const auto r = br::evaluate_impacts(strikes, events, {}, kin, q_default, 60.0);
  EXPECT_EQ(r.paired, 4u);
  EXPECT_EQ(r.misses, 0u);
  EXPECT_EQ(r.false_detections, 0u);
  EXPECT_EQ(r.confusion[0][0], 1);
  EXPECT_EQ(r.confusion[1][0], 1);
  EXPECT_EQ(r.confusion[1][1], 1);
  EXPECT_EQ(r.confusion[2][3], 1);
  int total = 0;
  for (const auto& row : r.confusion)
    for (int c : row) total += c;
  EXPECT_EQ(total, 4);
  EXPECT_EQ(r.right_span, 2u);
  EXPECT_DOUBLE_EQ(r.percent_right_span, 50.0);
  // Errors in span units: 0.7-0.5, 0.9-1.2, 1.8-1.9, 3.1-2.5 = 0.2, -0.3, -0.1, 0.6.
  EXPECT_NEAR(r.mae_units, (0.2 + 0.3 + 0.1 + 0.6) / 4, 1e-12);
  EXPECT_NEAR(r.mean_err_units, (0.2 - 0.3 - 0.1 + 0.6) / 4, 1e-12);
  const double m = 0.1;
  const double var =
      ((0.2 - m) * (0.2 - m) + (-0.3 - m) * (-0.3 - m) + (-0.1 - m) * (-0.1 - m) + (0.6 - m) * (0.6 - m)) / 4;
  EXPECT_NEAR(r.var_err_units, var, 1e-12);
}

TEST(EvaluateImpacts, GivenUnpairedEventsThenMissesAndFalseDetectionsPerMinute) {
  const std::vector<br::ReferenceStrike> strikes{{10.0, 2, 0.5}, {20.0, 3, 0.5}};
  // One paired, one 0.2 s off (a miss for strike 2 and a false detection),
  // one at a marker impact time.
  const std::vector<br::ImpactEvent> events{{10.02, 2, 2, 0.5, 9}, {20.2, 3, 3, 0.5, 9}, {30.0, 1, 1, 0.0, 99}};
  const Kinematics kin;
  auto r = br::evaluate_impacts(strikes, events, {}, kin, q_default, 120.0);
  EXPECT_EQ(r.misses, 1u);
  EXPECT_EQ(r.false_detections, 2u);
  EXPECT_DOUBLE_EQ(r.false_per_min, 1.0);
  // WHEN the truth names the marker ground contact THEN that event is explained.
  r = br::evaluate_impacts(strikes, events, {{30.01, "marker"}}, kin, q_default, 120.0);
  EXPECT_EQ(r.false_detections, 1u);
  EXPECT_EQ(r.other_true, 1u);
  EXPECT_FALSE(r.event_false[2]);
  EXPECT_TRUE(r.event_false[1]);
  EXPECT_DOUBLE_EQ(r.false_per_min, 0.5);
}

TEST(EvaluateImpacts, GivenWrongSpanThenMetresUseTheCraneStateAtTheStrikeTime) {
  const std::vector<br::ReferenceStrike> strikes{{5.0, 1, 0.0}};
  const std::vector<br::ImpactEvent> events{{5.0, 3, 3, 0.0, 9}};
  const Kinematics kin;
  std::vector<double> asked;
  JointState q;
  q.q4_m = 3.1;
  auto at = [&](double t) {
    asked.push_back(t);
    return q;
  };
  const auto r = br::evaluate_impacts(strikes, events, {}, kin, at, 60.0);
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_DOUBLE_EQ(asked[0], 5.0);
  // From unit 1 (arc 0) to unit 3: the arc length of unit 3 at that state.
  ASSERT_EQ(r.err_m.size(), 1u);
  EXPECT_NEAR(r.err_m[0], kin.unit_arc_m(3, q), 1e-9);
  EXPECT_GT(r.err_m[0], 0.5);
  EXPECT_NEAR(r.err_units[0], 2.0, 1e-12);
}

TEST(EvaluateAngles, GivenEstimatesAboveReferenceThenErrorIsPositiveInDegrees) {
  JointState r;
  r.q2_rad = 10.0 * 3.14159265358979323846 / 180.0;
  r.q3_rad = -5.0 * 3.14159265358979323846 / 180.0;
  const boomsense::crane::JointReferenceSeries track({{0.0, r}, {0.05, r}, {0.1, r}});
  const auto e = br::evaluate_angles({{0.02, 10.5, -5.25}, {0.08, 10.5, -4.75}, {5.0, 0, 0}}, track);
  EXPECT_EQ(e.without_reference, 1u);
  ASSERT_EQ(e.q2_err_deg.size(), 2u);
  EXPECT_NEAR(e.q2_err_deg[0], 0.5, 1e-9);
  EXPECT_NEAR(e.q3_err_deg[0], -0.25, 1e-9);
  EXPECT_NEAR(e.q2.mean, 0.5, 1e-9);
  EXPECT_NEAR(e.q3.mean, 0.0, 1e-9);
  EXPECT_NEAR(e.q3.rmse, 0.25, 1e-9);
}

TEST(GroupByLabel, GivenRepeatedLabelsThenErrorsGroupByNameAndEarlyTimesAreUnlabelled) {
  br::AngleEvaluation e;
  e.t_s = {0.5, 1.5, 2.5, 3.5};
  e.q2_err_deg = {9, 1, 2, 3};
  e.q3_err_deg = {9, -1, -2, -3};
  const auto g = br::group_by_label(e, {{3.0, "slew"}, {1.0, "slew"}, {2.0, "lift"}});
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].motion, "(unlabelled)");
  EXPECT_EQ(g[1].motion, "slew");
  EXPECT_EQ(g[1].q2_err_deg, (std::vector<double>{1, 3}));
  EXPECT_EQ(g[2].motion, "lift");
  EXPECT_NEAR(g[2].q3.mean, -2.0, 1e-12);
}

namespace {

// Largest number of one-to-one pairs within tolerance, by trying everything.
int brute_force_pairs(const std::vector<double>& r, const std::vector<double>& e, size_t i, std::vector<bool>& used,
                      double tol) {
  if (i == r.size()) return 0;
  int best = brute_force_pairs(r, e, i + 1, used, tol);
  for (size_t k = 0; k < e.size(); ++k) {
    if (used[k] || std::abs(r[i] - e[k]) > tol) continue;
    used[k] = true;
    best = std::max(best, 1 + brute_force_pairs(r, e, i + 1, used, tol));
    used[k] = false;
  }
  return best;
}

}  // namespace

TEST(PairByTime, GivenRandomSmallSetsThenPairCountEqualsBruteForceOptimumAndPairsAreValid) {
  std::mt19937 rng(12345);  // fixed seed: the same cases every run
  std::uniform_real_distribution<double> t(0.0, 0.3);
  std::uniform_int_distribution<int> count(0, 5);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<double> r(static_cast<size_t>(count(rng))), e(static_cast<size_t>(count(rng)));
    for (auto& x : r) x = t(rng);
    for (auto& x : e) x = t(rng);
    std::sort(r.begin(), r.end());
    std::sort(e.begin(), e.end());
    const auto p = br::pair_by_time(r, e, 0.05);
    std::vector<bool> used(e.size(), false);
    int pairs = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      if (p[i] < 0) continue;
      const auto k = static_cast<size_t>(p[i]);
      ASSERT_FALSE(used[k]) << "event paired twice, trial " << trial;
      used[k] = true;
      ASSERT_LE(std::abs(r[i] - e[k]), 0.05);
      ++pairs;
    }
    std::vector<bool> scratch(e.size(), false);
    ASSERT_EQ(pairs, brute_force_pairs(r, e, 0, scratch, 0.05)) << "trial " << trial;
  }
}

TEST(EvaluateImpacts, GivenRandomSessionsThenEveryStrikeAndEventIsCountedOnce) {
  std::mt19937 rng(777);
  std::uniform_real_distribution<double> t(0.0, 20.0), pos(0.0, 1.0);
  std::uniform_int_distribution<int> span(1, 5), count(0, 12);
  const Kinematics kin;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<br::ReferenceStrike> s(static_cast<size_t>(count(rng)));
    std::vector<br::ImpactEvent> e(static_cast<size_t>(count(rng)));
    std::vector<br::TrueImpact> truth(static_cast<size_t>(count(rng)));
    for (auto& x : s) x = {t(rng), span(rng), pos(rng)};
    for (auto& x : e) x = {t(rng), 1, span(rng), pos(rng), 1.0};
    for (auto& x : truth) x = {t(rng), "marker"};
    std::sort(s.begin(), s.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
    std::sort(e.begin(), e.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
    const auto r = br::evaluate_impacts(s, e, truth, kin, q_default, 20.0);
    ASSERT_EQ(r.paired + r.misses, s.size());
    ASSERT_EQ(r.paired + r.other_true + r.false_detections, e.size());
    int total = 0;
    for (const auto& row : r.confusion)
      for (int c : row) total += c;
    ASSERT_EQ(static_cast<size_t>(total), r.paired);
    ASSERT_LE(r.right_span, r.paired);
    ASSERT_EQ(r.err_units.size(), r.paired);
  }
}
