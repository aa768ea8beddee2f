#include <gtest/gtest.h>

#include "boomsense/client/sequence_tracker.hpp"

using boomsense::client::SequenceTracker;
using V = SequenceTracker::Verdict;

TEST(SequenceTracker, GivenInOrderFrames_ThenAllNewAndNothingLost) {
  SequenceTracker t;
  for (uint32_t s = 100; s < 200; ++s) EXPECT_EQ(t.accept(7, s), V::kNew);
  EXPECT_EQ(t.lost(), 0u);
}

TEST(SequenceTracker, GivenAFrameReceivedTwice_ThenTheSecondIsADuplicate) {
  SequenceTracker t;
  EXPECT_EQ(t.accept(7, 1), V::kNew);
  EXPECT_EQ(t.accept(7, 2), V::kNew);
  EXPECT_EQ(t.accept(7, 2), V::kDuplicate);
  EXPECT_EQ(t.accept(7, 1), V::kDuplicate);
  EXPECT_EQ(t.duplicates(), 2u);
}

TEST(SequenceTracker, GivenAGap_ThenItCountsAsLostUntilTheLateFrameArrives) {
  SequenceTracker t;
  t.accept(7, 10);
  t.accept(7, 14);  // 11, 12, 13 missing
  EXPECT_EQ(t.lost(), 3u);
  EXPECT_EQ(t.accept(7, 12), V::kNew);  // reordered, not lost
  EXPECT_EQ(t.lost(), 2u);
  EXPECT_EQ(t.accept(7, 12), V::kDuplicate);
}

TEST(SequenceTracker, GivenSequenceWrapAround_ThenNoLossIsCounted) {
  SequenceTracker t;
  t.accept(7, 0xFFFFFFFEu);
  EXPECT_EQ(t.accept(7, 0xFFFFFFFFu), V::kNew);
  EXPECT_EQ(t.accept(7, 0u), V::kNew);
  EXPECT_EQ(t.accept(7, 1u), V::kNew);
  EXPECT_EQ(t.lost(), 0u);
}

// One frame per datagram, as the server sends by default.
V feed(SequenceTracker& t, uint32_t session, uint32_t seq) {
  t.begin_datagram();
  return t.accept(session, seq);
}

TEST(SequenceTracker, GivenANewSessionWhileAnotherIsLive_ThenItIsHeldUntilTwoMoreDatagramsConfirmIt) {
  SequenceTracker t;
  feed(t, 7, 500);
  EXPECT_EQ(feed(t, 9, 0), V::kHeld);  // the server restarted, or a stray datagram
  EXPECT_EQ(feed(t, 9, 1), V::kHeld);
  EXPECT_EQ(feed(t, 9, 2), V::kResynced);
  EXPECT_EQ(t.sessions(), 2u);
  // The caller re-submits what it held, then the confirming frame: all new.
  EXPECT_EQ(t.accept(9, 0), V::kNew);
  EXPECT_EQ(t.accept(9, 1), V::kNew);
  EXPECT_EQ(t.accept(9, 2), V::kNew);
  EXPECT_EQ(feed(t, 7, 501), V::kNew);  // a late frame of the old session
  EXPECT_EQ(feed(t, 9, 3), V::kNew);
  EXPECT_EQ(feed(t, 7, 501), V::kDuplicate);
  EXPECT_EQ(feed(t, 9, 1), V::kDuplicate);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.rejected(), 0u);
}

TEST(SequenceTracker, GivenAStrayDatagramOfAnotherSession_ThenTheLiveSessionIsUndisturbed) {
  SequenceTracker t;
  for (uint32_t q = 0; q < 10; ++q) feed(t, 7, q);
  EXPECT_EQ(feed(t, 0xBAD, 123456), V::kHeld);
  for (uint32_t q = 10; q < 20; ++q) EXPECT_EQ(feed(t, 7, q), V::kNew);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.sessions(), 1u);
}

TEST(SequenceTracker, GivenOneDatagramOfTheLiveSessionFarAhead_ThenItIsHeldAndTheLiveRunAbandonsIt) {
  SequenceTracker t;
  for (uint32_t q = 0; q < 10; ++q) feed(t, 7, q);
  EXPECT_EQ(feed(t, 7, 1'000'009), V::kHeld);
  for (uint32_t q = 10; q < 5000; ++q) ASSERT_EQ(feed(t, 7, q), V::kNew) << q;
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.rejected(), 1u);
  // Frames continuing the forged run now start a new candidate, never a capture.
  EXPECT_EQ(feed(t, 7, 1'000'010), V::kHeld);
  EXPECT_EQ(feed(t, 7, 5000), V::kNew);
}

TEST(SequenceTracker, GivenOneDatagramOfManyFramesFarAhead_ThenItCannotConfirmItself) {
  SequenceTracker t;
  feed(t, 7, 0);
  t.begin_datagram();
  for (uint32_t q = 0; q < 255; ++q) EXPECT_EQ(t.accept(7, 100'000 + q), V::kHeld);
  EXPECT_EQ(feed(t, 7, 1), V::kNew);
}

TEST(SequenceTracker, GivenARealOutageLongerThanTheJumpLimit_ThenThreeDatagramsResyncAndTheGapIsLost) {
  SequenceTracker t;
  for (uint32_t q = 0; q < 10; ++q) feed(t, 7, q);
  EXPECT_EQ(feed(t, 7, 5000), V::kHeld);
  EXPECT_EQ(feed(t, 7, 5001), V::kHeld);
  EXPECT_EQ(feed(t, 7, 5002), V::kResynced);
  EXPECT_EQ(t.lost(), 4990u);  // 10..4999
  EXPECT_EQ(t.accept(7, 5000), V::kNew);
  EXPECT_EQ(t.accept(7, 5001), V::kNew);
  EXPECT_EQ(t.accept(7, 5002), V::kNew);
  EXPECT_EQ(feed(t, 7, 5003), V::kNew);
  EXPECT_EQ(feed(t, 7, 9), V::kTooOld);
  EXPECT_EQ(t.lost(), 4990u);
}

TEST(SequenceTracker, GivenAFrameOlderThanTheWindow_ThenItIsNotRecordedAgain) {
  SequenceTracker t;
  for (uint32_t q = 0; q <= SequenceTracker::kWindow + 10; q += 100) feed(t, 7, q);
  EXPECT_EQ(feed(t, 7, 0), V::kTooOld);
}
