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

// One frame per datagram, as the server sends by default, received at t_us.
V feed(SequenceTracker& t, uint32_t session, uint32_t seq, int64_t t_us) {
  t.begin_datagram(t_us);
  return t.accept(session, seq);
}

constexpr int64_t kSpan = SequenceTracker::kConfirmSpan_us;

// Session 7 live at 1 kHz: frames 0..9 at 0..9 ms. Returns when the next is due.
int64_t live_session(SequenceTracker& t) {
  for (uint32_t q = 0; q < 10; ++q) feed(t, 7, q, q * 1000);
  return 10'000;
}

TEST(SequenceTracker, GivenANewSessionWhileTheOldOneIsSilent_ThenItIsHeldUntilThreeDatagramsOverTheSpanConfirmIt) {
  SequenceTracker t;
  feed(t, 7, 500, 0);
  EXPECT_EQ(feed(t, 9, 0, 1000), V::kHeld);  // the server restarted, or a forged datagram
  EXPECT_EQ(feed(t, 9, 1, 2000), V::kHeld);
  EXPECT_EQ(feed(t, 9, 2, 3000), V::kHeld) << "three datagrams, but not over time yet";
  EXPECT_EQ(feed(t, 9, 3, 1000 + kSpan), V::kResynced);
  EXPECT_EQ(t.sessions(), 2u);
  // The caller re-submits what it held, then the confirming frame: all new.
  for (uint32_t q = 0; q <= 3; ++q) EXPECT_EQ(t.accept(9, q), V::kNew) << q;
  EXPECT_EQ(feed(t, 7, 501, 2 * kSpan), V::kNew);  // a late frame of the old session
  EXPECT_EQ(feed(t, 9, 4, 2 * kSpan), V::kNew);
  EXPECT_EQ(feed(t, 7, 501, 2 * kSpan), V::kDuplicate);
  EXPECT_EQ(feed(t, 9, 1, 2 * kSpan), V::kDuplicate);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.rejected(), 0u);
}

TEST(SequenceTracker, GivenABurstOfANewSessionWhileTheLiveOneGoesOn_ThenItIsNeverConfirmed) {
  // GIVEN a live session at 1 kHz
  SequenceTracker t;
  int64_t now = live_session(t);
  // WHEN three datagrams of a forged session arrive in one burst, and more
  // of it keep coming between the real ones for longer than the span
  EXPECT_EQ(feed(t, 0xF0F0, 0, now), V::kHeld);
  EXPECT_EQ(feed(t, 0xF0F0, 1, now), V::kHeld);
  EXPECT_EQ(feed(t, 0xF0F0, 2, now), V::kHeld);
  for (uint32_t q = 10; q < 400; ++q, now += 1000) {
    ASSERT_EQ(feed(t, 7, q, now), V::kNew) << q;
    ASSERT_EQ(feed(t, 0xF0F0, q, now + 500), V::kHeld) << q;
  }
  // THEN the live session goes on undisturbed and the forgery never counts
  EXPECT_EQ(t.sessions(), 1u);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_GE(t.rejected(), 390u);
}

TEST(SequenceTracker, GivenABurstOfTheLiveSessionFarAhead_ThenItIsHeldAndTheLiveRunAbandonsIt) {
  SequenceTracker t;
  int64_t now = live_session(t);
  for (uint32_t q = 0; q < 3; ++q) EXPECT_EQ(feed(t, 7, 1'000'009 + q, now), V::kHeld);  // one burst
  for (uint32_t q = 10; q < 5000; ++q, now += 1000) ASSERT_EQ(feed(t, 7, q, now), V::kNew) << q;
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.rejected(), 1u);
  // Frames continuing the forged run now start a new candidate, never a capture.
  EXPECT_EQ(feed(t, 7, 1'000'012, now), V::kHeld);
  EXPECT_EQ(feed(t, 7, 5000, now + 1000), V::kNew);
}

TEST(SequenceTracker, GivenAStrayDatagramOfAnotherSession_ThenTheLiveSessionIsUndisturbed) {
  SequenceTracker t;
  live_session(t);
  EXPECT_EQ(feed(t, 0xBAD, 123456, 10'000), V::kHeld);
  for (uint32_t q = 10; q < 20; ++q) EXPECT_EQ(feed(t, 7, q, q * 1000), V::kNew);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.sessions(), 1u);
}

TEST(SequenceTracker, GivenOneDatagramOfManyFramesFarAhead_ThenItCannotConfirmItself) {
  SequenceTracker t;
  feed(t, 7, 0, 0);
  t.begin_datagram(10 * kSpan);
  for (uint32_t q = 0; q < 255; ++q) EXPECT_EQ(t.accept(7, 100'000 + q), V::kHeld);
  EXPECT_EQ(feed(t, 7, 1, 10 * kSpan), V::kNew);
}

TEST(SequenceTracker, GivenARealOutageLongerThanTheJumpLimit_ThenThreeDatagramsOverTheSpanResyncAndTheGapIsLost) {
  SequenceTracker t;
  live_session(t);
  EXPECT_EQ(feed(t, 7, 5000, 5'000'000), V::kHeld);
  EXPECT_EQ(feed(t, 7, 5001, 5'001'000), V::kHeld);
  EXPECT_EQ(feed(t, 7, 5002, 5'002'000), V::kHeld);
  EXPECT_EQ(feed(t, 7, 5100, 5'000'000 + kSpan), V::kResynced);
  EXPECT_EQ(t.lost(), 4990u);  // 10..4999
  EXPECT_EQ(t.accept(7, 5000), V::kNew);
  EXPECT_EQ(t.accept(7, 5001), V::kNew);
  EXPECT_EQ(t.accept(7, 5002), V::kNew);
  EXPECT_EQ(t.accept(7, 5100), V::kNew);
  EXPECT_EQ(feed(t, 7, 5101, 5'000'000 + kSpan), V::kNew);
  EXPECT_EQ(feed(t, 7, 9, 5'000'000 + kSpan), V::kTooOld);
  EXPECT_EQ(t.lost(), 4990u + 97u);  // 5003..5099 of the held run were not received
}

TEST(SequenceTracker, GivenTheClockSteppedBackDuringACandidate_ThenTheSpanStartsAgain) {
  SequenceTracker t;
  feed(t, 7, 0, 10 * kSpan);
  EXPECT_EQ(feed(t, 9, 0, 10 * kSpan), V::kHeld);
  EXPECT_EQ(feed(t, 9, 1, 0), V::kHeld);  // stepped back by a second
  EXPECT_EQ(feed(t, 9, 2, 1000), V::kHeld);
  EXPECT_EQ(feed(t, 9, 3, kSpan), V::kResynced);
}

TEST(SequenceTracker, GivenAFrameOlderThanTheWindow_ThenItIsNotRecordedAgain) {
  SequenceTracker t;
  for (uint32_t q = 0; q <= SequenceTracker::kWindow + 10; q += 100) feed(t, 7, q, q * 1000);
  EXPECT_EQ(feed(t, 7, 0, 10 * kSpan), V::kTooOld);
}
