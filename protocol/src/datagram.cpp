#include "boomsense/protocol/datagram.hpp"

namespace boomsense::protocol {
namespace {

constexpr uint8_t kMagic0 = 0x42;  // 'B'
constexpr uint8_t kMagic1 = 0x53;  // 'S'

void put_u32(uint8_t* out, uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<uint8_t>(v >> (24 - 8 * i));
}
uint32_t get_u32(const uint8_t* in) noexcept {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | in[i];
  return v;
}
void put_i64(uint8_t* out, int64_t value) noexcept {
  const auto v = static_cast<uint64_t>(value);
  for (int i = 0; i < 8; ++i) out[i] = static_cast<uint8_t>(v >> (56 - 8 * i));
}
int64_t get_i64(const uint8_t* in) noexcept {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | in[i];
  return static_cast<int64_t>(v);
}

}  // namespace

size_t encode_datagram(const DatagramHeader& header, const DatagramRecord* records, size_t count, uint8_t* out,
                       size_t capacity) noexcept {
  if (count == 0 || count > kMaxRecordsPerDatagram) return 0;
  const size_t size = kDatagramHeaderSize + count * kDatagramRecordSize;
  if (size > capacity) return 0;
  out[0] = kMagic0;
  out[1] = kMagic1;
  out[2] = kDatagramVersion;
  out[3] = static_cast<uint8_t>(count);
  put_u32(out + 4, header.session_id);
  put_u32(out + 8, header.first_sequence);
  for (size_t r = 0; r < count; ++r) {
    uint8_t* rec = out + kDatagramHeaderSize + r * kDatagramRecordSize;
    put_i64(rec, records[r].send_time_us);
    for (size_t i = 0; i < kFrameSize; ++i) rec[8 + i] = records[r].frame_bytes[i];
  }
  return size;
}

DatagramError parse_datagram_header(const uint8_t* in, size_t size, DatagramHeader& out) noexcept {
  if (size < kDatagramHeaderSize) return DatagramError::kTooShort;
  if (in[0] != kMagic0 || in[1] != kMagic1) return DatagramError::kBadMagic;
  if (in[2] != kDatagramVersion) return DatagramError::kBadVersion;
  const size_t count = in[3];
  if (count == 0) return DatagramError::kZeroRecords;
  if (size != kDatagramHeaderSize + count * kDatagramRecordSize) return DatagramError::kBadLength;
  out.record_count = in[3];
  out.session_id = get_u32(in + 4);
  out.first_sequence = get_u32(in + 8);
  return DatagramError::kOk;
}

DatagramRecord datagram_record(const uint8_t* datagram, size_t index) noexcept {
  DatagramRecord record;
  const uint8_t* rec = datagram + kDatagramHeaderSize + index * kDatagramRecordSize;
  record.send_time_us = get_i64(rec);
  for (size_t i = 0; i < kFrameSize; ++i) record.frame_bytes[i] = rec[8 + i];
  return record;
}

const char* to_string(DatagramError error) noexcept {
  switch (error) {
    case DatagramError::kOk: return "ok";
    case DatagramError::kTooShort: return "shorter than the header";
    case DatagramError::kBadMagic: return "bad magic";
    case DatagramError::kBadVersion: return "unsupported version";
    case DatagramError::kBadLength: return "length does not match record count";
    case DatagramError::kZeroRecords: return "no records";
  }
  return "unknown";
}

}  // namespace boomsense::protocol
