// Forwarder: frames in a byte stream -> datagrams (envelope, stamps,
// sequence numbers, batching only within one read, drops counted).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "boomsense/protocol/datagram.hpp"
#include "boomsense/replay/stream.hpp"
#include "boomsense/server/forwarder.hpp"
#include "recording_sink.hpp"

namespace bp = boomsense::protocol;
namespace bs = boomsense::server;

using boomsense::testing::frames_bytes;
using boomsense::testing::RecordingSink;

TEST(Forwarder, GivenOneFramePerDatagram_WhenThreeFramesArriveInOneRead_ThenThreeDatagramsWithRisingSequence) {
  RecordingSink sink;
  bs::Forwarder fwd(sink, 0xCAFEF00D, bp::kSingleFrameDatagramSize);
  const auto bytes = frames_bytes(7, 0, 3);
  fwd.feed(bytes.data(), bytes.size(), 1'700'000'000'123'456);
  ASSERT_EQ(sink.datagrams.size(), 3u);
  for (uint32_t i = 0; i < 3; ++i) {
    bp::DatagramHeader h;
    ASSERT_EQ(bp::parse_datagram_header(sink.datagrams[i].data(), sink.datagrams[i].size(), h), bp::DatagramError::kOk);
    EXPECT_EQ(h.session_id, 0xCAFEF00Du);
    EXPECT_EQ(h.first_sequence, i);
    ASSERT_EQ(h.record_count, 1u);
    const auto rec = bp::datagram_record(sink.datagrams[i].data(), 0);
    EXPECT_EQ(rec.send_time_us, 1'700'000'000'123'456);
    // The frame travels verbatim.
    EXPECT_TRUE(std::equal(rec.frame_bytes, rec.frame_bytes + bp::kFrameSize, bytes.begin() + i * bp::kFrameSize));
  }
  EXPECT_EQ(fwd.stats().frames_sent, 3u);
}

TEST(Forwarder, GivenRoomForFourRecords_WhenSixFramesArriveInOneRead_ThenTwoDatagramsOfFourAndTwo) {
  RecordingSink sink;
  const size_t packet = bp::kDatagramHeaderSize + 4 * bp::kDatagramRecordSize;
  bs::Forwarder fwd(sink, 1, packet);
  const auto bytes = frames_bytes(7, 0, 6);
  fwd.feed(bytes.data(), bytes.size(), 5);
  ASSERT_EQ(sink.datagrams.size(), 2u);
  bp::DatagramHeader h0, h1;
  ASSERT_EQ(bp::parse_datagram_header(sink.datagrams[0].data(), sink.datagrams[0].size(), h0), bp::DatagramError::kOk);
  ASSERT_EQ(bp::parse_datagram_header(sink.datagrams[1].data(), sink.datagrams[1].size(), h1), bp::DatagramError::kOk);
  EXPECT_EQ(h0.record_count, 4u);
  EXPECT_EQ(h1.record_count, 2u);
  EXPECT_EQ(h1.first_sequence, 4u);
  EXPECT_LE(sink.datagrams[0].size(), packet);
}

TEST(Forwarder, GivenBatchingAllowed_WhenFramesArriveInSeparateReads_ThenEachReadIsSentAtOnce) {
  // Batching never waits for more frames: one read, one datagram.
  RecordingSink sink;
  bs::Forwarder fwd(sink, 1, 1400);
  const auto bytes = frames_bytes(7, 0, 2);
  fwd.feed(bytes.data(), bp::kFrameSize, 10);
  EXPECT_EQ(sink.datagrams.size(), 1u);
  fwd.feed(bytes.data() + bp::kFrameSize, bp::kFrameSize, 20);
  ASSERT_EQ(sink.datagrams.size(), 2u);
  EXPECT_EQ(bp::datagram_record(sink.datagrams[1].data(), 0).send_time_us, 20);
}

TEST(Forwarder, GivenAFrameSplitAcrossReads_WhenItCompletes_ThenItIsStampedWithTheReadOfItsLastByte) {
  RecordingSink sink;
  bs::Forwarder fwd(sink, 1, bp::kSingleFrameDatagramSize);
  const auto bytes = frames_bytes(7, 0, 1);
  fwd.feed(bytes.data(), 10, 100);
  EXPECT_TRUE(sink.datagrams.empty());
  fwd.feed(bytes.data() + 10, bytes.size() - 10, 250);
  ASSERT_EQ(sink.datagrams.size(), 1u);
  EXPECT_EQ(bp::datagram_record(sink.datagrams[0].data(), 0).send_time_us, 250);
}

TEST(Forwarder, GivenACorruptedFrame_WhenFed_ThenOnlyValidFramesAreSent) {
  RecordingSink sink;
  bs::Forwarder fwd(sink, 1, bp::kSingleFrameDatagramSize);
  auto bytes = frames_bytes(7, 0, 3);
  bytes[24 + 6] ^= 0x10;  // second frame's payload
  fwd.feed(bytes.data(), bytes.size(), 1);
  EXPECT_EQ(sink.datagrams.size(), 2u);
  EXPECT_GE(fwd.decoder_stats().checksum_failures, 1u);
}

TEST(Forwarder, GivenASinkThatRefuses_WhenFramesArrive_ThenTheyAreCountedDroppedAndSequenceStillAdvances) {
  RecordingSink sink;
  sink.accept = false;
  bs::Forwarder fwd(sink, 1, bp::kSingleFrameDatagramSize);
  const auto bytes = frames_bytes(7, 0, 2);
  fwd.feed(bytes.data(), bytes.size(), 1);
  EXPECT_EQ(fwd.stats().frames_dropped, 2u);
  EXPECT_EQ(fwd.stats().frames_sent, 0u);
  // The client sees the refused frames as a gap (a counted loss).
  EXPECT_EQ(fwd.next_sequence(), 2u);
}

TEST(Forwarder, GivenAPacketSizeBelowOneFrame_WhenConstructed_ThenItThrows) {
  RecordingSink sink;
  EXPECT_THROW(bs::Forwarder(sink, 1, bp::kSingleFrameDatagramSize - 1), std::invalid_argument);
}

TEST(Forwarder, GivenRandomBytesWithDelimiters_WhenFedInRandomReads_ThenEverySentRecordIsAValidFrame) {
  // Fuzz-style, fixed seed: whatever arrives, only checksummed frames leave.
  std::mt19937 rng(2024);
  RecordingSink sink;
  bs::Forwarder fwd(sink, 1, 1400);
  std::vector<uint8_t> junk(1 << 20);
  for (auto& b : junk) b = (rng() % 8 == 0) ? bp::kFrameDelimiter : static_cast<uint8_t>(rng());
  // Sprinkle valid frames so both paths run.
  const auto good = frames_bytes(9, 0, 200);
  for (size_t i = 0; i < 200; ++i) {
    const size_t at = rng() % (junk.size() - bp::kFrameSize);
    std::copy(good.begin() + static_cast<std::ptrdiff_t>(i * bp::kFrameSize),
              good.begin() + static_cast<std::ptrdiff_t>((i + 1) * bp::kFrameSize),
              junk.begin() + static_cast<std::ptrdiff_t>(at));
  }
  for (size_t pos = 0; pos < junk.size();) {
    const size_t n = std::min<size_t>(1 + rng() % 300, junk.size() - pos);
    fwd.feed(junk.data() + pos, n, static_cast<int64_t>(pos));
    pos += n;
  }
  size_t records = 0;
  for (const auto& d : sink.datagrams) {
    bp::DatagramHeader h;
    ASSERT_EQ(bp::parse_datagram_header(d.data(), d.size(), h), bp::DatagramError::kOk);
    for (size_t r = 0; r < h.record_count; ++r, ++records) {
      bp::ImuFrame f;
      EXPECT_EQ(bp::decode_frame(bp::datagram_record(d.data(), r).frame_bytes, f), bp::FrameError::kOk);
    }
  }
  EXPECT_EQ(records, fwd.decoder_stats().frames_accepted);
  EXPECT_GE(records, 150u);  // most sprinkled frames survive (some were overwritten by later ones)
}
