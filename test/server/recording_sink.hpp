// What the server tests forward into and feed from: a sink that keeps every
// datagram (and refuses them, as a full socket buffer does, when told to),
// and the byte stream of a unit's generated frames.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "boomsense/protocol/datagram.hpp"
#include "boomsense/protocol/frame.hpp"
#include "boomsense/replay/stream.hpp"
#include "boomsense/server/forwarder.hpp"

namespace boomsense::testing {

class RecordingSink final : public server::DatagramSink {
 public:
  bool send(const uint8_t* data, size_t size) override {
    datagrams.emplace_back(data, data + size);
    return accept;
  }
  // The frames the datagrams carry, by their headers.
  size_t frames() const {
    size_t n = 0;
    for (const auto& d : datagrams) {
      protocol::DatagramHeader h;
      if (protocol::parse_datagram_header(d.data(), d.size(), h) == protocol::DatagramError::kOk) n += h.record_count;
    }
    return n;
  }
  std::vector<std::vector<uint8_t>> datagrams;
  bool accept = true;
};

// Frames first..first+count-1 of unit `serial` at 1 kHz, as it sends them.
inline std::vector<uint8_t> frames_bytes(uint32_t serial, size_t first, size_t count) {
  std::vector<uint8_t> out;
  for (size_t i = first; i < first + count; ++i) {
    uint8_t f[protocol::kFrameSize];
    protocol::encode_frame(replay::generated_frame(serial, i, 1000.0), f);
    out.insert(out.end(), f, f + protocol::kFrameSize);
  }
  return out;
}

}  // namespace boomsense::testing
