#include "boomsense/timing/counter_unwrap.hpp"

#include <gtest/gtest.h>

namespace bt = boomsense::timing;

TEST(CounterUnwrap, ContinuesPastTheWrapAt2To32) {
  bt::CounterUnwrapper u;
  EXPECT_EQ(u.unwrap(4294967000u), 4294967000LL);
  EXPECT_EQ(u.unwrap(4294967295u), 4294967295LL);
  EXPECT_EQ(u.unwrap(0u), 4294967296LL);
  EXPECT_EQ(u.unwrap(704u), 4294968000LL);
}

TEST(CounterUnwrap, SlightlyOutOfOrderSampleAcrossTheWrapMapsBeforeTheNewest) {
  bt::CounterUnwrapper u;
  u.unwrap(4294967000u);
  u.unwrap(100u);                                  // just after the wrap
  EXPECT_EQ(u.unwrap(4294967100u), 4294967100LL);  // late frame from before it
  EXPECT_EQ(u.unwrap(200u), 4294967496LL);
}

TEST(CounterUnwrap, SeveralWrapsInSequence) {
  bt::CounterUnwrapper u;
  int64_t expected = 0;
  for (int i = 0; i < 10 * 8; ++i) {  // steps of 2^29 us: 8 per wrap
    EXPECT_EQ(u.unwrap(static_cast<uint32_t>(expected & 0xFFFFFFFF)), expected);
    expected += int64_t{1} << 29;
  }
}

TEST(CounterUnwrap, HostTimeResolvesASilenceLongerThanTheCounterRange) {
  // GIVEN a unit silent for 2 h 10 min (more than one 71.6 min wrap)
  bt::CounterUnwrapper u;
  const int64_t h0 = 1700000000000000;
  u.unwrap(1000u, h0);
  const int64_t elapsed = 7800LL * 1000000;
  const auto device = static_cast<uint32_t>((1000 + elapsed) & 0xFFFFFFFF);
  // WHEN the next frame arrives THEN it is placed the right number of wraps on
  EXPECT_EQ(u.unwrap(device, h0 + elapsed + 3000), 1000 + elapsed);
  // while without host time it would be placed within half a wrap
  bt::CounterUnwrapper blind;
  blind.unwrap(1000u);
  EXPECT_NE(blind.unwrap(device), 1000 + elapsed);
}

TEST(CounterUnwrap, PeekDoesNotChangeTheState) {
  bt::CounterUnwrapper u;
  u.unwrap(4294967000u);
  EXPECT_EQ(u.peek(5u), 4294967301LL);
  EXPECT_EQ(u.peek(4294966000u), 4294966000LL);
  EXPECT_EQ(u.unwrap(4294967200u), 4294967200LL);
}
