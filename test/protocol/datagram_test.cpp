#include "boomsense/protocol/datagram.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace bp = boomsense::protocol;

TEST(Datagram, SingleFrameDatagramIs44Bytes) {
  EXPECT_EQ(bp::kSingleFrameDatagramSize, 44u);
  EXPECT_EQ(bp::records_per_datagram(43), 0u);
  EXPECT_EQ(bp::records_per_datagram(44), 1u);
  EXPECT_EQ(bp::records_per_datagram(75), 1u);
  EXPECT_EQ(bp::records_per_datagram(76), 2u);
  EXPECT_EQ(bp::records_per_datagram(65507), 255u);
}

TEST(Datagram, RoundTripsHeaderTimesAndVerbatimFrames) {
  bp::DatagramRecord records[3];
  for (int r = 0; r < 3; ++r) {
    records[r].send_time_us = 1700000000123456LL + r;
    for (size_t i = 0; i < bp::kFrameSize; ++i)
      records[r].frame_bytes[i] = static_cast<uint8_t>(static_cast<size_t>(r) * 31 + i);
  }
  bp::DatagramHeader header{0xDEADBEEF, 0xFFFFFFFE, 3};
  std::vector<uint8_t> buf(200);
  const size_t n = bp::encode_datagram(header, records, 3, buf.data(), buf.size());
  ASSERT_EQ(n, 12u + 3 * 32u);
  bp::DatagramHeader parsed;
  ASSERT_EQ(bp::parse_datagram_header(buf.data(), n, parsed), bp::DatagramError::kOk);
  EXPECT_EQ(parsed.session_id, 0xDEADBEEFu);
  EXPECT_EQ(parsed.first_sequence, 0xFFFFFFFEu);
  EXPECT_EQ(parsed.record_count, 3);
  for (size_t r = 0; r < 3; ++r) {
    const bp::DatagramRecord rec = bp::datagram_record(buf.data(), r);
    EXPECT_EQ(rec.send_time_us, records[r].send_time_us);
    for (size_t i = 0; i < bp::kFrameSize; ++i) EXPECT_EQ(rec.frame_bytes[i], records[r].frame_bytes[i]);
  }
}

TEST(Datagram, RejectsMalformedEnvelopes) {
  bp::DatagramRecord record;
  std::vector<uint8_t> buf(64);
  const size_t n = bp::encode_datagram({1, 2, 1}, &record, 1, buf.data(), buf.size());
  ASSERT_EQ(n, 44u);
  bp::DatagramHeader h;
  EXPECT_EQ(bp::parse_datagram_header(buf.data(), 11, h), bp::DatagramError::kTooShort);
  EXPECT_EQ(bp::parse_datagram_header(buf.data(), 43, h), bp::DatagramError::kBadLength);
  EXPECT_EQ(bp::parse_datagram_header(buf.data(), 45, h), bp::DatagramError::kBadLength);
  auto bad = buf;
  bad[0] = 'X';
  EXPECT_EQ(bp::parse_datagram_header(bad.data(), n, h), bp::DatagramError::kBadMagic);
  bad = buf;
  bad[2] = 2;
  EXPECT_EQ(bp::parse_datagram_header(bad.data(), n, h), bp::DatagramError::kBadVersion);
  bad = buf;
  bad[3] = 0;
  EXPECT_EQ(bp::parse_datagram_header(bad.data(), 12, h), bp::DatagramError::kZeroRecords);
  EXPECT_EQ(bp::encode_datagram({}, &record, 1, buf.data(), 43), 0u);
  EXPECT_EQ(bp::encode_datagram({}, &record, 0, buf.data(), 64), 0u);
}
