// The two detectors: ours (BandDetector) and the design document's.
#include "boomsense/impacts/detector.hpp"
#include "boomsense/impacts/band_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "synthetic_strikes.hpp"

namespace bi = boomsense::impacts;
using bi::testing::Strike;
using bi::testing::SyntheticBoom;

namespace {

template <typename Detector>
std::vector<bi::ImpactEvent> run(Detector& detector, const SyntheticBoom& boom, const std::vector<Strike>& strikes,
                                 double duration_s, uint32_t seed, double motion_mps2 = 0.0, double motion_hz = 1.5) {
  bi::testing::run_samples(
      boom, strikes, duration_s, seed, [&](const bi::UnitSample& s) { detector.push(s); }, motion_mps2, motion_hz);
  detector.flush();
  return detector.events();
}

}  // namespace

TEST(BandDetector, GivenAStrikeOnSpan3WhenDetectedThenOnsetsFollowTheArrivalsAndUnit3OrUnit4IsPrimary) {
  SyntheticBoom boom;
  bi::BandDetector detector;
  const Strike strike{3, 0.3, 3.0, 30.0};
  const auto events = run(detector, boom, {strike}, 4.0, 1);
  ASSERT_EQ(events.size(), 1u);
  const bi::ImpactEvent& e = events[0];
  EXPECT_EQ(e.primary_unit, 3);
  EXPECT_GE(e.detected_count(), 4);
  for (int u = 1; u <= 6; ++u) {
    const auto& o = e.units[static_cast<size_t>(u - 1)];
    if (!o.detected) continue;
    // AIC picks the start of the rise to within two samples.
    EXPECT_NEAR(o.onset_s, boom.arrival_s(strike.span, strike.position, u, strike.t_s), 0.002) << "unit " << u;
    EXPECT_GT(o.snr, 3.5) << u;
    EXPECT_GE(o.crossing_s, o.onset_s - 1e-12) << u;
  }
  EXPECT_GT(e.magnitude_mps2, 5.0);  // the primary unit's transient
}

TEST(BandDetector, GivenGravityNoiseAndAValveSlamThenNoEventWhileTheDesignDocumentDetectorFires) {
  // GIVEN a valve slam at 3.0 s: every unit swings by 6 m/s^2 at 8 Hz, dying out in 0.3 s
  SyntheticBoom boom;
  bi::BandDetector band;
  bi::DesignDocumentDetector dd;
  bi::testing::run_samples(boom, {}, 5.0, 2, [&](bi::UnitSample s) {
    const double tau = s.t_s - 3.0;
    if (tau > 0 && tau < 0.3) {
      const double a = 6.0 * std::sin(2 * 3.14159265358979 * 8.0 * tau) * std::exp(-tau / 0.1);
      s.accel_mps2[0] += a;
      s.transient_mps2 += std::abs(a);
    }
    band.push(s);
    dd.push(s);
  });
  band.flush();
  dd.flush();
  // THEN the high-passed magnitude stays at the noise floor ...
  EXPECT_TRUE(band.events().empty());
  // ... where the design document's thresholds on the transient acceleration fire.
  EXPECT_FALSE(dd.events().empty());
}

TEST(BandDetector, GivenALongRingDownThenItDoesNotTriggerAgain) {
  // GIVEN strikes whose ringing lasts ~0.4 s, 2.5 s apart
  SyntheticBoom boom;
  bi::BandDetector detector;
  const auto events = run(detector, boom, {{2, 0.5, 3.0, 50.0}, {4, 0.5, 5.5, 50.0}}, 7.0, 3);
  // THEN one event each
  ASSERT_EQ(events.size(), 2u);
  EXPECT_NEAR(events[0].time_s, 3.0, 0.01);
  EXPECT_NEAR(events[1].time_s, 5.5, 0.01);
}

TEST(BandDetector, ThresholdsFollowEachUnitsOwnNoiseFloor) {
  // GIVEN unit 6 ten times noisier than the others and a weak strike on span 2
  SyntheticBoom boom;
  boom.noise_mps2[5] = 0.5;
  bi::BandDetector detector;
  const auto events = run(detector, boom, {{2, 0.2, 3.0, 4.0}}, 4.0, 4);
  // THEN the floors are each unit's own (a 4th-order high-pass at 40 Hz keeps
  // ~96 % of white noise: |a_hp| RMS ~ sqrt(3) sigma)
  EXPECT_NEAR(detector.noise_floor_mps2(1), std::sqrt(3.0) * 0.05, 0.02);
  EXPECT_NEAR(detector.noise_floor_mps2(6), std::sqrt(3.0) * 0.5, 0.15);
  // AND the weak strike is found by the quiet units, and the noisy unit 6 never fires
  ASSERT_EQ(events.size(), 1u);
  EXPECT_FALSE(events[0].units[5].detected);
  EXPECT_TRUE(events[0].units[1].detected);
}

TEST(BandDetector, GivenASpikeOnOneUnitOnlyThenTheEventIsDiscarded) {
  SyntheticBoom boom;
  bi::BandDetector detector;
  bi::testing::run_samples(boom, {}, 4.0, 5, [&](bi::UnitSample s) {
    if (s.unit == 4 && std::abs(s.t_s - 3.0001) < 0.0005) s.accel_mps2[0] += 30.0;
    detector.push(s);
  });
  detector.flush();
  EXPECT_TRUE(detector.events().empty());
  EXPECT_EQ(detector.stats().single_unit_discarded, 1u);
}

TEST(BandDetector, NeverTriggersDuringItsWarmUp) {
  SyntheticBoom boom;
  bi::BandDetector detector;
  EXPECT_TRUE(run(detector, boom, {{3, 0.5, 0.8, 40.0}}, 1.8, 6).empty());
}

TEST(BandDetector, RejectsNaNUnknownUnitsAndOutOfOrderSamplesAndCountsThem) {
  bi::BandDetector detector;
  detector.push({1, 0.0, {0, 0, 9.81}, 0});
  detector.push({1, 0.0, {0, 0, 9.81}, 0});  // same time
  detector.push({1, 0.001, {std::nan(""), 0, 9.81}, 0});
  detector.push({7, 0.002, {0, 0, 9.81}, 0});  // no such unit
  EXPECT_EQ(detector.stats().samples_rejected, 3u);
}

TEST(BandDetector, AnEventWaitsForALaggingUnitThenClosesAfterMaxWait) {
  // GIVEN unit 5 stops at 3.0 s (before a strike at 3.2 s) but is still recent
  SyntheticBoom boom;
  bi::BandDetector detector;
  size_t seen_at_3_5 = 99;
  bi::testing::run_samples(boom, {{2, 0.5, 3.2, 30.0}}, 5.0, 7, [&](const bi::UnitSample& s) {
    if (s.unit == 5 && s.t_s > 3.0) return;
    detector.push(s);
    if (s.unit == 1 && std::abs(s.t_s - 3.5) < 0.0005) seen_at_3_5 = detector.events().size();
  });
  // THEN nothing is closed while unit 5 might still deliver, then one event
  EXPECT_EQ(seen_at_3_5, 0u);
  ASSERT_EQ(detector.events().size(), 1u);
  EXPECT_FALSE(detector.events()[0].units[4].detected);
}

TEST(DesignDocumentDetector, DetectionTimeIsTheFirstSampleAboveTauOfEquation10) {
  // GIVEN quiet units (0.1 m/s^2) and a step to 5 m/s^2 at 2.0 s on units 1..3
  bi::DesignDocumentDetector detector;
  for (int i = 0; i < 3000; ++i) {
    const double t = i * 0.001;
    for (int u = 1; u <= 6; ++u) {
      const double arrival = 2.0 + 0.002 * (u - 1);
      const double m = (u <= 3 && t >= arrival - 1e-9 && t < arrival + 0.05) ? 5.0 : 0.1;
      detector.push({u, t, {0, 0, 9.81}, m});
    }
  }
  detector.flush();
  ASSERT_EQ(detector.events().size(), 1u);
  const auto& e = detector.events()[0];
  EXPECT_EQ(e.primary_unit, 1);
  EXPECT_EQ(e.detected_count(), 3);
  // tau = max(0.1 + 3 * 0 + 0.5, 2.6) = 2.6: the step's first sample
  EXPECT_NEAR(e.units[0].noise_mps2, 2.6, 1e-9);
  EXPECT_NEAR(e.units[1].crossing_s, 2.002, 1e-9);
  EXPECT_NEAR(e.units[2].crossing_s, 2.004, 1e-9);
  EXPECT_DOUBLE_EQ(e.magnitude_mps2, 5.0);
}
