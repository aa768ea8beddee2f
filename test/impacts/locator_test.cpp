// The locators and the cross-validated choice between them, on the synthetic
// boom of synthetic_strikes.hpp.
#include "boomsense/impacts/locator.hpp"
#include "boomsense/impacts/locator_selection.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>

#include "synthetic_strikes.hpp"

namespace bi = boomsense::impacts;
using bi::testing::Strike;
using bi::testing::SyntheticBoom;

namespace {

const std::vector<double> kRow{0.1, 0.3, 0.5, 0.7, 0.9};

struct Score {
  int right = 0, total = 0;
  double mae = 0;
};

Score score(const bi::WaveModel& model, const SyntheticBoom& boom, uint32_t seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  Score s;
  for (int span = 1; span <= 5; ++span)
    for (double p : {0.15, 0.45, 0.62, 0.85}) {
      const bi::ImpactEvent e = bi::testing::model_event(boom, {span, p, 100.0, 30.0}, rng);
      const bi::ImpactLocation l = model.locate(e, {scale});
      ++s.total;
      if (!l.located) continue;
      s.right += l.span == span ? 1 : 0;
      s.mae += std::abs((l.span - 1 + l.position) - (span - 1 + p));
    }
  s.mae /= s.total;
  return s;
}

}  // namespace

TEST(PathShares, CountTheStruckSpanByPositionAndEveryCrossedSpanWhole) {
  const bi::PerSpan to_unit1 = bi::path_shares(3, 0.25, 1);
  EXPECT_EQ(to_unit1, (bi::PerSpan{1, 1, 0.25, 0, 0}));
  const bi::PerSpan to_unit6 = bi::path_shares(3, 0.25, 6);
  EXPECT_EQ(to_unit6, (bi::PerSpan{0, 0, 0.75, 1, 1}));
  const bi::PerSpan to_unit4 = bi::path_shares(3, 0.25, 4);
  EXPECT_EQ(to_unit4, (bi::PerSpan{0, 0, 0.75, 0, 0}));
}

TEST(WaveModel, GivenNoiselessStrikesWhenFittedThenTravelTimesAndLatenciesAreRecovered) {
  SyntheticBoom boom;
  boom.hears[5] = true;
  auto row = bi::testing::calibration_row(boom, kRow, 3, 1);
  // noiseless picks: regenerate with zero pick noise
  std::mt19937 rng(2);
  for (auto& c : row) c.event = bi::testing::model_event(boom, {c.span, c.position, c.event.trigger_s, 30.0}, rng, 0.0);
  bi::WaveModel::Params p;
  const bi::WaveModel m = bi::WaveModel::fit(row, p);
  const auto& f = m.fit_result();
  // Spans 1..4 are crossed whole by some strike and pinned; the pick noise
  // model's 1/snr term is nearly 0 here.
  for (size_t j = 0; j < 4; ++j) EXPECT_NEAR(f.travel_s[j], boom.travel_s[j], 0.0004) << "span " << j + 1;
  for (size_t u = 1; u < 5; ++u)
    EXPECT_NEAR(f.delay_s[u] - f.delay_s[0], boom.delay_s[u] - boom.delay_s[0], 0.0004) << "unit " << u + 1;
  // Attenuation of the inner spans within 15 %.
  for (size_t j = 1; j < 4; ++j) EXPECT_NEAR(f.attenuation[j], boom.attenuation[j], 0.15 * boom.attenuation[j]) << j;
}

TEST(WaveModel, GivenACalibrationRowWhenLocatingFreshStrikesThenSpansAreRight) {
  SyntheticBoom boom;
  const auto row = bi::testing::calibration_row(boom, kRow, 3, 3);
  const bi::WaveModel m = bi::WaveModel::fit(row, {});
  const Score s = score(m, boom, 4);
  EXPECT_GE(s.right, s.total - 2);
  EXPECT_LT(s.mae, 0.08);
}

TEST(WaveModel, FollowsTheTelescopeWhenToldSpan2sScale) {
  // GIVEN a calibration at nominal extension and strikes with the telescope out by 40 %
  SyntheticBoom boom;
  const bi::WaveModel m = bi::WaveModel::fit(bi::testing::calibration_row(boom, kRow, 3, 5), {});
  SyntheticBoom extended = boom;
  extended.span2_scale = 1.4;
  std::mt19937 rng(6);
  double err_told = 0, err_blind = 0;
  for (double p : {0.2, 0.35, 0.65, 0.8}) {
    const bi::ImpactEvent e = bi::testing::model_event(extended, {2, p, 50.0, 35.0}, rng, 0.0001);
    err_told += std::abs(m.locate(e, {1.4}).position - p);
    err_blind += std::abs(m.locate(e, {1.0}).position - p);
  }
  // THEN told the scale it locates span 2 well, blind it is off
  EXPECT_LT(err_told / 4, 0.05);
  EXPECT_GT(err_blind, 2 * err_told);
}

TEST(Span2Tracker, MeasuresTheTelescopeFromStrikesThatCrossSpan2) {
  SyntheticBoom boom;
  const bi::WaveModel m = bi::WaveModel::fit(bi::testing::calibration_row(boom, kRow, 3, 7), {});
  SyntheticBoom extended = boom;
  extended.span2_scale = 1.3;
  bi::Span2Tracker tracker(m.fit_result().travel_s[1]);
  std::mt19937 rng(8);
  for (int i = 0; i < 6; ++i) {
    const bi::ImpactEvent e = bi::testing::model_event(extended, {i % 2 ? 1 : 3, 0.4, 10.0 + i, 40.0}, rng);
    const bi::ImpactLocation l = m.locate(e, {tracker.scale()});
    if (auto t = m.span2_travel_observed(e, l)) tracker.observe(*t);
  }
  EXPECT_GE(tracker.observations(), 4);
  EXPECT_NEAR(tracker.scale(), 1.3, 0.1);
}

TEST(WaveModel, RejectsAnEventNoStrikePositionExplains) {
  SyntheticBoom boom;
  bi::WaveModel m = bi::WaveModel::fit(bi::testing::calibration_row(boom, kRow, 3, 9), {});
  m.set_max_cost(3.0);
  std::mt19937 rng(10);
  bi::ImpactEvent e = bi::testing::model_event(boom, {3, 0.5, 20.0, 40.0}, rng);
  EXPECT_TRUE(m.locate(e).located);
  // Units 1 and 5 reporting 20 ms early: no point on the boom is that close to both.
  e.units[0].onset_s -= 0.02;
  e.units[4].onset_s -= 0.02;
  EXPECT_FALSE(m.locate(e).located);
}

TEST(WaveModel, TooFewStrikesIsAnError) {
  SyntheticBoom boom;
  auto row = bi::testing::calibration_row(boom, {0.5}, 1, 11);
  row.resize(5);
  EXPECT_THROW(bi::WaveModel::fit(row, {}), std::runtime_error);
}

TEST(LocatorSelection, LeaveOneSeriesOutPrefersTheWaveModelWhereTheDesignDocumentsRulesDoNotFit) {
  // GIVEN a boom whose spans are not the Kesla's (the rules' constants are
  // tuned to its timings)
  SyntheticBoom boom;
  boom.travel_s = {0.006, 0.009, 0.002, 0.008, 0.004};
  const auto row = bi::testing::calibration_row(boom, kRow, 4, 12);
  const bi::LocatorSelection sel = bi::select_locator(row);
  // THEN every candidate was scored on every strike, and a wave model wins
  ASSERT_EQ(sel.scores.size(), bi::SelectionParams::default_candidates().size());
  for (const auto& s : sel.scores) EXPECT_EQ(s.strikes, static_cast<int>(row.size())) << s.candidate.name();
  EXPECT_EQ(sel.chosen.kind, bi::LocatorKind::kWave);
  EXPECT_EQ(sel.series, 4);
  EXPECT_GT(sel.max_cost, 0.0);
  EXPECT_NE(sel.reason.find(sel.chosen.name()), std::string::npos);
}

TEST(LocatorSelection, BeyondADeafUnitThePositionIsTheSpansCalibrationMean) {
  // GIVEN unit 6 (on the chassis) hears nothing: positions on span 5 are unobservable
  SyntheticBoom boom;
  boom.hears[5] = false;
  const auto row = bi::testing::calibration_row(boom, {0.3, 0.5, 0.7}, 4, 13);
  const bi::LocatorSelection sel = bi::select_locator(row);
  ASSERT_EQ(sel.chosen.kind, bi::LocatorKind::kWave);
  EXPECT_EQ(sel.position_mode[4], bi::PositionMode::kMean);
  EXPECT_NEAR(sel.locator.wave()->fit_result().mean_position[4], 0.5, 1e-9);
}

TEST(LocatorSelection, SeriesComeFromGapsInTheReferenceTimes) {
  const std::vector<double> t{1, 3, 5, 7, 30, 32, 34, 60, 62};
  EXPECT_EQ(bi::series_from_times(t), (std::vector<int>{0, 0, 0, 0, 1, 1, 1, 2, 2}));
  // Without gaps: four contiguous blocks.
  const std::vector<double> even{1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(bi::series_from_times(even), (std::vector<int>{0, 0, 1, 1, 2, 2, 3, 3}));
}

TEST(Locators, RoundTripThroughJsonLocatesIdentically) {
  SyntheticBoom boom;
  const auto row = bi::testing::calibration_row(boom, kRow, 3, 14);
  const bi::LocatorSelection sel = bi::select_locator(row);
  nlohmann::json j;
  bi::to_json(j, sel.locator);
  const bi::ImpactLocator back = bi::impact_locator_from_json(nlohmann::json::parse(j.dump()));
  std::mt19937 rng(15);
  for (int span = 1; span <= 5; ++span) {
    const bi::ImpactEvent e = bi::testing::model_event(boom, {span, 0.4, 5.0, 30.0}, rng);
    const auto a = sel.locator.locate(e, {}), b = back.locate(e, {});
    EXPECT_EQ(a.span, b.span);
    EXPECT_DOUBLE_EQ(a.position, b.position);
    EXPECT_EQ(a.located, b.located);
  }
  EXPECT_THROW(bi::impact_locator_from_json(nlohmann::json{{"kind", "magic"}}), std::runtime_error);
}

TEST(DesignDocumentLocator, SideRulesFollowSection442) {
  bi::ImpactEvent e;
  const auto set = [&](int unit, double t) {
    auto& o = e.units[static_cast<size_t>(unit - 1)];
    o.detected = true;
    o.crossing_s = o.onset_s = t;
  };
  // Unit 3 primary: tip side (unit 2) 5 ms later, base side (unit 4) 3 ms:
  // 5 <= 3/2 + 4 = 5.5 -> span 2.
  set(3, 0.0);
  set(2, 0.005);
  set(4, 0.003);
  e.primary_unit = 3;
  EXPECT_EQ(bi::DesignDocumentLocator::decide_span(e), 2);
  // Unit 5 primary with unit 4 3 ms later: span 4; 4 ms later: span 5.
  e = {};
  set(5, 0.0);
  set(4, 0.003);
  e.primary_unit = 5;
  EXPECT_EQ(bi::DesignDocumentLocator::decide_span(e), 4);
  e.units[3].crossing_s = 0.004;
  EXPECT_EQ(bi::DesignDocumentLocator::decide_span(e), 5);
}
