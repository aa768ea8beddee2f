// The UDP datagram's envelope (protocol/datagram.hpp) on arbitrary packets.
// Properties: an accepted datagram is exactly header + N records with
// 1 <= N <= 255, magic and version right; its records re-encode, with its
// header, to the very bytes received; a rejected one gets a named error; the
// frame inside each record decodes or fails without touching the record.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "boomsense/protocol/datagram.hpp"
#include "fuzz_support.hpp"

namespace bp = boomsense::protocol;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  bp::DatagramHeader header;
  const bp::DatagramError error = bp::parse_datagram_header(data, size, header);
  FUZZ_CHECK(bp::to_string(error) != nullptr && *bp::to_string(error) != '\0', "an error without a name");
  if (error != bp::DatagramError::kOk) return 0;

  FUZZ_CHECK(size >= bp::kSingleFrameDatagramSize, "accepted a datagram shorter than one record");
  FUZZ_CHECK(data[0] == 'B' && data[1] == 'S' && data[2] == bp::kDatagramVersion, "accepted a bad magic or version");
  FUZZ_CHECK(header.record_count >= 1, "accepted zero records");
  FUZZ_CHECK(size == bp::kDatagramHeaderSize + header.record_count * bp::kDatagramRecordSize,
             "length is not header + count records");
  FUZZ_CHECK(bp::records_per_datagram(size) >= header.record_count, "records_per_datagram below the count it holds");

  std::vector<bp::DatagramRecord> records;
  for (size_t i = 0; i < header.record_count; ++i) {
    records.push_back(bp::datagram_record(data, i));
    bp::ImuFrame frame;
    const bp::FrameError fe = bp::decode_frame(records.back().frame_bytes, frame);
    if (fe == bp::FrameError::kOk) {
      uint8_t again[bp::kFrameSize];
      bp::encode_frame(frame, again);
      FUZZ_CHECK(std::memcmp(again, records.back().frame_bytes, bp::kFrameSize) == 0, "frame does not re-encode");
    }
  }
  std::vector<uint8_t> encoded(size + 16);
  const size_t n = bp::encode_datagram(header, records.data(), records.size(), encoded.data(), encoded.size());
  FUZZ_CHECK(n == size, "re-encoded datagram has another length");
  FUZZ_CHECK(std::memcmp(encoded.data(), data, size) == 0, "re-encoded datagram differs from the bytes received");
  return 0;
}
