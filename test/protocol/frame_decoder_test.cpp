#include "boomsense/protocol/frame_decoder.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace bp = boomsense::protocol;

namespace {

bp::ImuFrame frame_n(uint32_t n) {
  bp::ImuFrame f;
  f.serial = 0x0D0D0D;  // worst case: delimiter bytes everywhere
  f.accel_raw[0] = static_cast<int16_t>(n * 7);
  f.accel_raw[1] = 0x0D0D;
  f.accel_raw[2] = static_cast<int16_t>(-static_cast<int32_t>(n));
  f.gyro_raw[0] = 0x0D00;
  f.gyro_raw[1] = static_cast<int16_t>(n * 13);
  f.gyro_raw[2] = 0x000D;
  f.temp_raw = static_cast<int16_t>(n);
  f.device_us = 1000u * n;
  return f;
}

void append(std::vector<uint8_t>& out, const bp::ImuFrame& f) {
  uint8_t bytes[bp::kFrameSize];
  bp::encode_frame(f, bytes);
  out.insert(out.end(), bytes, bytes + bp::kFrameSize);
}

struct Collected {
  std::vector<bp::ImuFrame> frames;
  std::vector<size_t> ends;
};

Collected feed_in_chunks(bp::FrameDecoder& decoder, const std::vector<uint8_t>& bytes, size_t chunk) {
  Collected c;
  for (size_t pos = 0; pos < bytes.size(); pos += chunk) {
    const size_t n = std::min(chunk, bytes.size() - pos);
    decoder.feed(bytes.data() + pos, n, [&](const bp::ImuFrame& f, size_t end) {
      c.frames.push_back(f);
      c.ends.push_back(pos + end);
    });
  }
  return c;
}

}  // namespace

TEST(FrameDecoder, DecodesBackToBackFramesInAnyChunking) {
  std::vector<uint8_t> bytes;
  for (uint32_t i = 0; i < 50; ++i) append(bytes, frame_n(i));
  for (size_t chunk : {size_t{1}, size_t{5}, size_t{23}, size_t{24}, size_t{25}, size_t{1000}}) {
    bp::FrameDecoder decoder;
    const Collected c = feed_in_chunks(decoder, bytes, chunk);
    ASSERT_EQ(c.frames.size(), 50u) << "chunk " << chunk;
    for (uint32_t i = 0; i < 50; ++i) {
      EXPECT_EQ(c.frames[i], frame_n(i));
      EXPECT_EQ(c.ends[i], (i + 1) * bp::kFrameSize);  // stamped at its last byte
    }
    EXPECT_EQ(decoder.stats().frames_accepted, 50u);
    EXPECT_EQ(decoder.stats().checksum_failures, 0u);
    EXPECT_EQ(decoder.stats().bytes_skipped, 0u);
  }
}

TEST(FrameDecoder, ResyncsAfterStartingMidFrame) {
  std::vector<uint8_t> bytes;
  for (uint32_t i = 0; i < 10; ++i) append(bytes, frame_n(i));
  for (size_t cut = 1; cut < bp::kFrameSize; ++cut) {
    std::vector<uint8_t> tail(bytes.begin() + static_cast<long>(cut), bytes.end());
    for (size_t chunk : {size_t{1}, size_t{7}, size_t{4096}}) {
      bp::FrameDecoder decoder;
      const Collected c = feed_in_chunks(decoder, tail, chunk);
      ASSERT_EQ(c.frames.size(), 9u) << "cut " << cut << " chunk " << chunk;
      EXPECT_EQ(c.frames.front(), frame_n(1));
      EXPECT_EQ(decoder.stats().bytes_skipped, bp::kFrameSize - cut);
    }
  }
}

TEST(FrameDecoder, ResyncsAfterDelimiterInsidePayloadOfACorruptedFrame) {
  std::vector<uint8_t> bytes;
  append(bytes, frame_n(1));
  append(bytes, frame_n(2));
  bytes[24 + 10] ^= 0x40;  // corrupt frame 2's payload: its checksum fails
  append(bytes, frame_n(3));
  for (size_t chunk : {size_t{1}, size_t{3}, size_t{100}}) {
    bp::FrameDecoder decoder;
    const Collected c = feed_in_chunks(decoder, bytes, chunk);
    ASSERT_EQ(c.frames.size(), 2u);
    EXPECT_EQ(c.frames[0], frame_n(1));
    EXPECT_EQ(c.frames[1], frame_n(3));
    EXPECT_GE(decoder.stats().checksum_failures, 1u);
    EXPECT_EQ(decoder.stats().bytes_skipped, bp::kFrameSize);
  }
}

TEST(FrameDecoder, TruncatedFrameIsDroppedAndTheNextOneKept) {
  std::vector<uint8_t> bytes;
  append(bytes, frame_n(1));
  std::vector<uint8_t> partial;
  append(partial, frame_n(2));
  bytes.insert(bytes.end(), partial.begin(), partial.begin() + 11);  // cable glitch
  append(bytes, frame_n(3));
  append(bytes, frame_n(4));
  for (size_t chunk : {size_t{1}, size_t{24}, size_t{1000}}) {
    bp::FrameDecoder decoder;
    const Collected c = feed_in_chunks(decoder, bytes, chunk);
    ASSERT_EQ(c.frames.size(), 3u) << chunk;
    EXPECT_EQ(c.frames[0], frame_n(1));
    EXPECT_EQ(c.frames[1], frame_n(3));
    EXPECT_EQ(c.frames[2], frame_n(4));
    EXPECT_EQ(decoder.stats().bytes_skipped, 11u);
  }
}

TEST(FrameDecoder, GarbageYieldsNoFrameAndIsCounted) {
  std::mt19937 rng(42);
  std::vector<uint8_t> garbage(100000);
  for (auto& b : garbage) b = static_cast<uint8_t>(rng() & 0x0F ? rng() : 0x0D);
  bp::FrameDecoder decoder;
  size_t frames = 0;
  decoder.feed(garbage.data(), garbage.size(), [&](const bp::ImuFrame&, size_t) { ++frames; });
  // A random candidate passes a 16-bit sum with probability ~1/65536; with
  // ~6000 delimiters a handful at most may pass. What matters is the count.
  EXPECT_LE(frames, 3u);
  EXPECT_GT(decoder.stats().checksum_failures, 1000u);
  EXPECT_EQ(decoder.stats().bytes_skipped + frames * bp::kFrameSize + decoder.pending_bytes(), garbage.size());
}

TEST(FrameDecoder, RecoversAfterGarbageBurstsBetweenFrames) {
  std::mt19937 rng(7);
  std::vector<uint8_t> bytes;
  std::vector<bp::ImuFrame> sent;
  for (uint32_t i = 0; i < 400; ++i) {
    if (i % 10 == 5) {
      const size_t n = rng() % 40;
      for (size_t k = 0; k < n; ++k) bytes.push_back(k % 3 == 0 ? 0x0D : static_cast<uint8_t>(rng()));
    }
    sent.push_back(frame_n(i));
    append(bytes, sent.back());
  }
  bp::FrameDecoder decoder;
  const Collected c = feed_in_chunks(decoder, bytes, 17);
  // Every sent frame that was not overlapped by a lucky false candidate arrives;
  // with a 16-bit checksum all 400 are expected for this seed.
  ASSERT_EQ(c.frames.size(), sent.size());
  EXPECT_EQ(c.frames, sent);
}

TEST(FrameDecoder, ResetDropsAPartialCandidate) {
  std::vector<uint8_t> bytes;
  append(bytes, frame_n(1));
  bp::FrameDecoder decoder;
  size_t frames = 0;
  decoder.feed(bytes.data(), 10, [&](const bp::ImuFrame&, size_t) { ++frames; });
  EXPECT_EQ(decoder.pending_bytes(), 10u);
  decoder.reset();
  decoder.feed(bytes.data() + 10, 14, [&](const bp::ImuFrame&, size_t) { ++frames; });
  EXPECT_EQ(frames, 0u);
  decoder.feed(bytes.data(), 24, [&](const bp::ImuFrame&, size_t) { ++frames; });
  EXPECT_EQ(frames, 1u);
}
