#include "boomsense/can/transport.hpp"

#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "boomsense/can/j1939.hpp"

namespace bc = boomsense::can;

namespace {
std::vector<uint8_t> payload(size_t n) {
  std::vector<uint8_t> v(n);
  std::iota(v.begin(), v.end(), uint8_t{1});
  return v;
}

void feed(bc::TransportReassembler& r, const std::vector<bc::CanFrame>& frames, bc::TransportOutput& out) {
  for (const auto& f : frames) EXPECT_TRUE(r.push(f, out));
}

bool has_issue(const bc::TransportOutput& out, bc::TransportIssueKind kind) {
  for (const auto& i : out.issues)
    if (i.kind == kind) return true;
  return false;
}

constexpr uint32_t kPgn = 0xFF10;
constexpr uint8_t kEcu = 0x80;
constexpr uint8_t kCabin = 0x25;
}  // namespace

TEST(TransportBam, GivenAnnouncementAndAllPacketsWhenReassembledThenMessageEqualsPayloadWithoutPadding) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  const auto data = payload(20);  // 3 packets, the last padded
  feed(r, bc::make_bam_frames(kPgn, kEcu, data, 1000000, 50000), out);
  ASSERT_EQ(out.messages.size(), 1u);
  EXPECT_EQ(out.messages[0].data, data);
  EXPECT_EQ(out.messages[0].pgn, kPgn);
  EXPECT_EQ(out.messages[0].source, kEcu);
  EXPECT_EQ(out.messages[0].destination, bc::kGlobalAddress);
  EXPECT_EQ(out.messages[0].t_us, 1000000 + 3 * 50000);
  EXPECT_TRUE(out.issues.empty());
  EXPECT_EQ(r.active_sessions(), 0u);
}

TEST(TransportBam, LargestMessageOf1785BytesReassembles) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  const auto data = payload(bc::kTpMaxBytes);
  feed(r, bc::make_bam_frames(kPgn, kEcu, data, 0, 10000), out);
  ASSERT_EQ(out.messages.size(), 1u);
  EXPECT_EQ(out.messages[0].data, data);
}

TEST(TransportBam, GivenGapLongerThanT1WhenNextPacketArrivesThenSessionTimesOutAndPacketIsUnexpected) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  auto frames = bc::make_bam_frames(kPgn, kEcu, payload(20), 0, 50000);
  frames[2].t_us = frames[1].t_us + 750001;  // T1 = 750 ms exceeded
  frames[3].t_us = frames[2].t_us + 50000;
  feed(r, frames, out);
  EXPECT_TRUE(out.messages.empty());
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kTimeout));
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kUnexpectedData));
}

TEST(TransportBam, GapOfExactlyT1IsStillOnTime) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  auto frames = bc::make_bam_frames(kPgn, kEcu, payload(20), 0, 750000);
  feed(r, frames, out);
  EXPECT_EQ(out.messages.size(), 1u);
}

TEST(TransportBam, PollAloneExpiresAnIdleSession) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  auto frames = bc::make_bam_frames(kPgn, kEcu, payload(20), 0, 50000);
  r.push(frames[0], out);
  r.poll(700000, out);
  EXPECT_EQ(r.active_sessions(), 1u);
  r.poll(800000, out);
  EXPECT_EQ(r.active_sessions(), 0u);
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kTimeout));
}

TEST(TransportBam, SkippedSequenceNumberDropsTheSession) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  auto frames = bc::make_bam_frames(kPgn, kEcu, payload(30), 0, 50000);
  frames.erase(frames.begin() + 2);  // packet 2 lost
  feed(r, frames, out);
  EXPECT_TRUE(out.messages.empty());
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kBadSequence));
}

TEST(TransportBam, NewAnnouncementFromSameSourceReplacesTheOpenOne) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  auto first = bc::make_bam_frames(kPgn, kEcu, payload(30), 0, 50000);
  r.push(first[0], out);
  r.push(first[1], out);
  const auto second_data = payload(10);
  feed(r, bc::make_bam_frames(0xFF20, kEcu, second_data, 200000, 50000), out);
  ASSERT_EQ(out.messages.size(), 1u);
  EXPECT_EQ(out.messages[0].pgn, 0xFF20u);
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kSessionReplaced));
}

TEST(TransportBam, TwoSourcesInterleavedBothComplete) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  auto a = bc::make_bam_frames(kPgn, 0x80, payload(21), 0, 50000);
  auto b = bc::make_bam_frames(kPgn, 0x81, payload(14), 10000, 50000);
  for (size_t i = 0; i < a.size(); ++i) {
    r.push(a[i], out);
    if (i < b.size()) r.push(b[i], out);
  }
  ASSERT_EQ(out.messages.size(), 2u);
  EXPECT_EQ(out.messages[0].source + out.messages[1].source, 0x80 + 0x81);
}

TEST(TransportBam, ImpossibleAnnouncementIsReportedNotOpened) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  auto frames = bc::make_bam_frames(kPgn, kEcu, payload(20), 0, 50000);
  frames[0].data[3] = 5;  // 20 bytes need 3 packets
  r.push(frames[0], out);
  EXPECT_EQ(r.active_sessions(), 0u);
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kBadAnnouncement));
  out.clear();
  auto small = bc::make_bam_frames(kPgn, kEcu, payload(8), 0, 50000);  // 8 bytes fit one frame
  r.push(small[0], out);
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kBadAnnouncement));
}

TEST(Transport, NonTransportFramesAreNotConsumed) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  bc::CanFrame f;
  f.extended = true;
  f.id = 0x0CFF1080;
  f.len = 8;
  EXPECT_FALSE(r.push(f, out));
  f.extended = false;
  f.id = 0x123;
  EXPECT_FALSE(r.push(f, out));
}

TEST(TransportRtsCts, ListenerReassemblesAnObservedSessionWithWindowsAndRetransmission) {
  bc::TransportReassembler r;  // listen only
  bc::TransportOutput out;
  const auto data = payload(40);  // 6 packets
  int64_t t = 0;
  r.push(bc::make_rts_frame(kPgn, kEcu, kCabin, data.size(), 4, t), out);
  r.push(bc::make_cts_frame(kPgn, kCabin, kEcu, 4, 1, t += 10000), out);
  for (uint8_t seq = 1; seq <= 4; ++seq) r.push(bc::make_dt_frame(kEcu, kCabin, data, seq, t += 5000), out);
  // The receiver asks again from packet 3 (retransmission), then to the end.
  r.push(bc::make_cts_frame(kPgn, kCabin, kEcu, 4, 3, t += 10000), out);
  for (uint8_t seq = 3; seq <= 6; ++seq) r.push(bc::make_dt_frame(kEcu, kCabin, data, seq, t += 5000), out);
  ASSERT_EQ(out.messages.size(), 1u) << (out.issues.empty() ? "" : bc::to_string(out.issues[0].kind));
  EXPECT_EQ(out.messages[0].data, data);
  EXPECT_EQ(out.messages[0].destination, kCabin);
  EXPECT_TRUE(out.to_send.empty());  // a listener never transmits
}

TEST(TransportRtsCts, ResponderAnswersCtsWindowsAndEndOfMessageAck) {
  bc::TransportReassembler r({.own_address = kCabin, .packets_per_cts = 2});
  bc::TransportOutput out;
  const auto data = payload(33);  // 5 packets
  r.push(bc::make_rts_frame(kPgn, kEcu, kCabin, data.size(), 0xFF, 0), out);
  ASSERT_EQ(out.to_send.size(), 1u);
  const bc::CanFrame cts = out.to_send[0];
  const bc::J1939Id cts_id = bc::decode_j1939_id(cts.id);
  EXPECT_EQ(cts_id.pgn, bc::kPgnTpCm);
  EXPECT_EQ(cts_id.source, kCabin);
  EXPECT_EQ(cts_id.destination, kEcu);
  EXPECT_EQ(cts.data[0], bc::kTpCts);
  EXPECT_EQ(cts.data[1], 2);  // window
  EXPECT_EQ(cts.data[2], 1);  // from packet 1
  out.clear();

  int64_t t = 0;
  std::vector<uint8_t> windows;
  for (uint8_t seq = 1; seq <= 5; ++seq) {
    r.push(bc::make_dt_frame(kEcu, kCabin, data, seq, t += 5000), out);
    for (const auto& f : out.to_send) {
      if (f.data[0] == bc::kTpCts) windows.push_back(f.data[2]);
    }
    if (seq < 5) out.to_send.clear();
  }
  EXPECT_EQ(windows, (std::vector<uint8_t>{3, 5}));
  ASSERT_EQ(out.messages.size(), 1u);
  EXPECT_EQ(out.messages[0].data, data);
  ASSERT_EQ(out.to_send.size(), 1u);
  EXPECT_EQ(out.to_send[0].data[0], bc::kTpEndOfMsgAck);
  EXPECT_EQ(out.to_send[0].data[1], 33);
  EXPECT_EQ(out.to_send[0].data[3], 5);
}

TEST(TransportRtsCts, ResponderAbortsWithTimeoutReasonWhenDataStopsForT2) {
  bc::TransportReassembler r({.own_address = kCabin});
  bc::TransportOutput out;
  r.push(bc::make_rts_frame(kPgn, kEcu, kCabin, 20, 0xFF, 0), out);
  out.clear();
  r.poll(1250000, out);
  EXPECT_TRUE(out.to_send.empty());
  r.poll(1250001, out);
  ASSERT_EQ(out.to_send.size(), 1u);
  EXPECT_EQ(out.to_send[0].data[0], bc::kTpAbort);
  EXPECT_EQ(out.to_send[0].data[1], bc::kAbortTimeout);
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kTimeout));
}

TEST(TransportRtsCts, ListenerHoldCtsExtendsTheDeadlineToT4) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  const auto data = payload(20);
  r.push(bc::make_rts_frame(kPgn, kEcu, kCabin, data.size(), 0xFF, 0), out);
  r.push(bc::make_cts_frame(kPgn, kCabin, kEcu, 0, 0, 100000), out);  // hold
  r.poll(100000 + 1050000, out);
  EXPECT_EQ(r.active_sessions(), 1u);
  r.push(bc::make_cts_frame(kPgn, kCabin, kEcu, 3, 1, 1100000), out);
  for (uint8_t seq = 1; seq <= 3; ++seq) r.push(bc::make_dt_frame(kEcu, kCabin, data, seq, 1100000 + seq * 1000), out);
  EXPECT_EQ(out.messages.size(), 1u);
}

TEST(TransportRtsCts, AbortFromEitherSideClosesTheSession) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  r.push(bc::make_rts_frame(kPgn, kEcu, kCabin, 20, 0xFF, 0), out);
  r.push(bc::make_abort_frame(kPgn, kCabin, kEcu, 1, 1000), out);
  EXPECT_EQ(r.active_sessions(), 0u);
  EXPECT_TRUE(has_issue(out, bc::TransportIssueKind::kAbortReceived));
}

TEST(TransportRtsCts, SameSourceMayRunBamAndDirectedSessionAtOnce) {
  bc::TransportReassembler r;
  bc::TransportOutput out;
  const auto a = payload(14);
  const auto b = payload(15);
  r.push(bc::make_rts_frame(kPgn, kEcu, kCabin, b.size(), 0xFF, 0), out);
  auto bam = bc::make_bam_frames(0xFF20, kEcu, a, 1000, 1000);
  for (const auto& f : bam) r.push(f, out);
  for (uint8_t seq = 1; seq <= 3; ++seq) r.push(bc::make_dt_frame(kEcu, kCabin, b, seq, 10000 + seq), out);
  ASSERT_EQ(out.messages.size(), 2u);
  EXPECT_EQ(out.messages[0].data, a);
  EXPECT_EQ(out.messages[1].data, b);
}

// Fuzz-style: random transport frames never crash and never leave more
// sessions open than the limit.
TEST(Transport, RandomTransportTrafficNeverCrashesAndRespectsTheSessionLimit) {
  const bc::TransportParams p{.own_address = kCabin, .max_sessions = 8};
  bc::TransportReassembler r(p);
  bc::TransportOutput out;
  std::mt19937 rng(11);
  int64_t t = 0;
  for (int i = 0; i < 200000; ++i) {
    bc::CanFrame f;
    f.extended = true;
    const uint32_t pgn = (rng() & 1) ? bc::kPgnTpCm : bc::kPgnTpDt;
    f.id = bc::encode_j1939_id(
        {7, pgn, static_cast<uint8_t>(rng() % 12), static_cast<uint8_t>((rng() & 1) ? kCabin : rng() % 256)});
    f.len = static_cast<uint8_t>(rng() % 9);
    for (auto& b : f.data) b = static_cast<uint8_t>(rng());
    if (pgn == bc::kPgnTpCm && (rng() & 1)) f.data[0] = std::array<uint8_t, 5>{16, 17, 19, 32, 255}[rng() % 5];
    if (rng() % 4 == 0) f.data[0] = static_cast<uint8_t>(1 + rng() % 4);
    f.t_us = t += static_cast<int64_t>(rng() % 20000);
    r.push(f, out);
    ASSERT_LE(r.active_sessions(), p.max_sessions);
    out.clear();
  }
}
