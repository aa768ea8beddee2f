#include "boomsense/timing/path_delay.hpp"

#include <gtest/gtest.h>

#include <random>

namespace bt = boomsense::timing;

TEST(PathDelay, GivenJitteredRoundTripsWhenFilteredThenTheFastestGivesTheOneWayDelay) {
  // 0.4 ms each way at best, exponential queueing on top, 50 us at the server.
  std::mt19937 rng(3);
  std::exponential_distribution<double> queue(1.0 / 300.0);
  bt::PathDelayEstimator est;
  for (int i = 0; i < 500; ++i) {
    const int64_t t1 = 1700000000000000 + i * 1000000;
    const auto up = 400 + static_cast<int64_t>(queue(rng));
    const auto down = 400 + static_cast<int64_t>(queue(rng));
    ASSERT_TRUE(est.push(t1, t1 + up + 50 + down));
  }
  EXPECT_NEAR(*est.one_way_min_delay_s(), 0.000425, 0.00002) << "the server's 50 us counts half";
}

TEST(PathDelay, GivenAnOldMinimumWhenItLeavesTheWindowThenTheNextBestTakesOver) {
  bt::PathDelayEstimator est(10.0);
  EXPECT_FALSE(est.one_way_min_delay_s().has_value());
  est.push(0, 200);            // 200 us round trip at t = 0
  est.push(5000000, 5000800);  // 800 us
  EXPECT_DOUBLE_EQ(*est.one_way_min_delay_s(), 100e-6);
  est.push(12000000, 12000600);  // 600 us; the first is 12 s old
  EXPECT_DOUBLE_EQ(*est.one_way_min_delay_s(), 300e-6);
}

TEST(PathDelay, GivenANegativeRoundTripThenItIsRefused) {
  bt::PathDelayEstimator est;
  EXPECT_FALSE(est.push(2000, 1000));  // the clock stepped back
  EXPECT_FALSE(est.one_way_min_delay_s().has_value());
}
