// The serial line's frame decoder (protocol/frame_decoder.hpp) on arbitrary
// byte streams, fed in arbitrary pieces, against a slow reference decoder
// written from INTERFACES section 1 alone: a frame is 24 bytes starting with
// 0x0D whose checksum (sum of bytes 0..21 mod 65536, big-endian in 22..23)
// holds; the stream is scanned from the left, a good frame is taken whole and
// the scan resumes after it, anything else moves the scan one byte on.
// Properties: the decoder accepts exactly the reference's frames, at the
// same end offsets, whatever the piece sizes; every decoded frame re-encodes
// to the bytes it came from; the counters add up to the bytes fed.
//
// Input: byte 0 seeds the piece sizes, the rest is the stream.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "boomsense/protocol/frame.hpp"
#include "boomsense/protocol/frame_decoder.hpp"
#include "fuzz_support.hpp"

namespace bp = boomsense::protocol;

namespace {

struct Accepted {
  size_t end_offset = 0;
  bp::ImuFrame frame;
};

std::vector<Accepted> reference_decode(const uint8_t* data, size_t size) {
  std::vector<Accepted> out;
  size_t i = 0;
  while (i + bp::kFrameSize <= size) {
    unsigned sum = 0;
    for (size_t k = 0; k < 22; ++k) sum += data[i + k];
    const unsigned stated = (static_cast<unsigned>(data[i + 22]) << 8) | data[i + 23];
    if (data[i] == 0x0D && (sum & 0xFFFFu) == stated) {
      bp::ImuFrame f;
      f.serial = (static_cast<uint32_t>(data[i + 1]) << 16) | (static_cast<uint32_t>(data[i + 2]) << 8) | data[i + 3];
      auto i16 = [&](size_t at) {
        return static_cast<int16_t>(static_cast<uint16_t>((static_cast<unsigned>(data[i + at]) << 8) | data[i + at + 1]));
      };
      for (size_t a = 0; a < 3; ++a) {
        f.accel_raw[a] = i16(4 + 2 * a);
        f.gyro_raw[a] = i16(10 + 2 * a);
      }
      f.temp_raw = i16(16);
      f.device_us = (static_cast<uint32_t>(data[i + 18]) << 24) | (static_cast<uint32_t>(data[i + 19]) << 16) |
                    (static_cast<uint32_t>(data[i + 20]) << 8) | data[i + 21];
      i += bp::kFrameSize;
      out.push_back({i, f});
    } else {
      ++i;
    }
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  uint32_t piece_seed = data[0] * 2654435761u + 1u;
  ++data;
  --size;

  const std::vector<Accepted> expected = reference_decode(data, size);

  bp::FrameDecoder decoder;
  std::vector<Accepted> got;
  size_t pos = 0;
  while (pos < size) {
    // Piece sizes 1..64 (a serial read returns whatever has arrived).
    piece_seed = piece_seed * 1664525u + 1013904223u;
    const size_t piece = std::min<size_t>(size - pos, 1 + (piece_seed >> 24) % 64);
    const size_t base = pos;
    const size_t n = decoder.feed(data + pos, piece, [&](const bp::ImuFrame& f, size_t end_offset) {
      FUZZ_CHECK(end_offset >= 1 && end_offset <= piece, "end offset outside the piece fed");
      got.push_back({base + end_offset, f});
    });
    FUZZ_CHECK(n <= piece / bp::kFrameSize + 1, "more frames than the bytes can hold");
    pos += piece;
  }

  FUZZ_CHECK(got.size() == expected.size(),
             "accepted " + std::to_string(got.size()) + " frames, reference " + std::to_string(expected.size()));
  for (size_t k = 0; k < got.size(); ++k) {
    FUZZ_CHECK(got[k].end_offset == expected[k].end_offset, "frame " + std::to_string(k) + " ends elsewhere");
    FUZZ_CHECK(got[k].frame == expected[k].frame, "frame " + std::to_string(k) + " decoded differently");
    uint8_t encoded[bp::kFrameSize];
    bp::encode_frame(got[k].frame, encoded);
    const uint8_t* original = data + got[k].end_offset - bp::kFrameSize;
    for (size_t b = 0; b < bp::kFrameSize; ++b)
      FUZZ_CHECK(encoded[b] == original[b], "frame " + std::to_string(k) + " does not re-encode to its bytes");
  }
  const bp::FrameDecoderStats& stats = decoder.stats();
  FUZZ_CHECK(stats.frames_accepted == got.size(), "frames_accepted disagrees with the sink");
  FUZZ_CHECK(stats.bytes_skipped + stats.frames_accepted * bp::kFrameSize + decoder.pending_bytes() == size,
             "skipped + accepted + pending bytes != bytes fed");
  FUZZ_CHECK(decoder.pending_bytes() < bp::kFrameSize, "a whole frame held as pending");
  return 0;
}
