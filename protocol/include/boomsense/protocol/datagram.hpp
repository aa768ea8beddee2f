// UDP datagram server -> client (docs/protocol.md has the byte table).
//
// Version 1, big-endian:
//   0  2  magic "BS" (0x42 0x53)
//   2  1  version = 1
//   3  1  record count N (1..kMaxRecordsPerDatagram)
//   4  4  server session id (random per server start: a restart is seen)
//   8  4  sequence number of the first record (+1 per frame, wraps)
//  12  N*32 records: int64 send time (server CLOCK_REALTIME, microseconds
//      since the Unix epoch, when the frame's last byte was read), then the
//      24-byte frame exactly as it came from the serial line.
// Freestanding like frame.hpp (no heap, no exceptions).
#pragma once

#include "boomsense/protocol/frame.hpp"

namespace boomsense::protocol {

inline constexpr uint8_t kDatagramVersion = 1;
inline constexpr size_t kDatagramHeaderSize = 12;
inline constexpr size_t kDatagramRecordSize = 8 + kFrameSize;
inline constexpr size_t kSingleFrameDatagramSize = kDatagramHeaderSize + kDatagramRecordSize;
inline constexpr size_t kMaxRecordsPerDatagram = 255;

struct DatagramHeader {
  uint32_t session_id = 0;
  uint32_t first_sequence = 0;
  uint8_t record_count = 0;
};

struct DatagramRecord {
  int64_t send_time_us = 0;
  uint8_t frame_bytes[kFrameSize] = {};
};

// How many records fit a datagram of at most `packet_size` bytes (0 if none).
constexpr size_t records_per_datagram(size_t packet_size) noexcept {
  if (packet_size < kSingleFrameDatagramSize) return 0;
  const size_t n = (packet_size - kDatagramHeaderSize) / kDatagramRecordSize;
  return n > kMaxRecordsPerDatagram ? kMaxRecordsPerDatagram : n;
}

// Writes the header and `count` records; returns the bytes written, or 0 if
// `capacity` is too small or count is 0 or too large.
size_t encode_datagram(const DatagramHeader& header, const DatagramRecord* records, size_t count, uint8_t* out,
                       size_t capacity) noexcept;

enum class DatagramError : uint8_t { kOk, kTooShort, kBadMagic, kBadVersion, kBadLength, kZeroRecords };
const char* to_string(DatagramError error) noexcept;

// Checks the envelope (magic, version, length == header + count records).
// Records are then read with datagram_record(); the frame inside is not
// checked here (decode_frame does that).
DatagramError parse_datagram_header(const uint8_t* in, size_t size, DatagramHeader& out) noexcept;
DatagramRecord datagram_record(const uint8_t* datagram, size_t index) noexcept;

}  // namespace boomsense::protocol
