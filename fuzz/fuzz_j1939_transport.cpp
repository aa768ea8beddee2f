// J1939-21 transport reassembly (can/transport.hpp) on arbitrary frame
// sequences, with a well-formed BAM woven in. The input is a payload length
// and payload for the BAM, then 14-byte frame records (time step, 29-bit
// identifier steered towards TP.CM / TP.DT, length, 8 data bytes).
// Properties:
//  * every message completed is 9..1785 bytes, at the time of the frame
//    that completed it, with an 18-bit PGN;
//  * open sessions never exceed max_sessions;
//  * every frame the responder sends is an 8-byte extended TP.CM from its
//    own address;
//  * push() claims exactly the TP.CM and TP.DT frames;
//  * the BAM from source 0x33 (which no other frame involves) arrives
//    exactly once with its bytes, unless a session limit refused it.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "boomsense/can/j1939.hpp"
#include "boomsense/can/transport.hpp"
#include "fuzz_support.hpp"

namespace bc = boomsense::can;

namespace {
constexpr uint8_t kBamSource = 0x33;
constexpr int kOwnAddress = 0x25;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const size_t bam_len = bc::kTpMinBytes + ((static_cast<size_t>(data[0]) << 8 | data[1]) % (bc::kTpMaxBytes - 8));
  data += 2;
  size -= 2;
  std::vector<uint8_t> payload(bam_len);
  for (size_t i = 0; i < bam_len; ++i) payload[i] = i < size ? data[i] : static_cast<uint8_t>(i * 7);
  const size_t used = std::min(size, bam_len);
  data += used;
  size -= used;

  const int64_t t0_us = 1'700'000'000'000'000;
  std::vector<bc::CanFrame> frames = bc::make_bam_frames(0xFEE0, kBamSource, payload, t0_us + 1000, 100'000);
  const size_t bam_frames = frames.size();
  int64_t t_us = t0_us;
  for (size_t pos = 0; pos + 14 <= size; pos += 14) {
    const uint8_t* r = data + pos;
    t_us += static_cast<int64_t>(r[0] & 0x7F) * 10'000;  // 0..1.27 s: inside and beyond T1..T4
    bc::J1939Id id;
    id.priority = static_cast<uint8_t>(r[1] & 7);
    const uint8_t pf = (r[1] >> 3) % 4 == 0 ? r[2] : ((r[1] >> 3) % 2 == 0 ? 0xEC : 0xEB);
    id.destination = r[3];
    id.pgn = pf < 240 ? static_cast<uint32_t>(pf) << 8 : (static_cast<uint32_t>(pf) << 8) | r[3];
    id.source = r[4];
    if (id.source == kBamSource || (pf < 240 && id.destination == kBamSource)) continue;
    bc::CanFrame f;
    f.t_us = t_us;
    f.extended = (r[0] & 0x80) == 0;
    f.id = f.extended ? bc::encode_j1939_id(id) : (bc::encode_j1939_id(id) & bc::kStandardIdMask);
    f.len = static_cast<uint8_t>(r[5] % 9);
    for (size_t i = 0; i < 8; ++i) f.data[i] = r[6 + i];
    frames.push_back(f);
  }
  std::stable_sort(frames.begin(), frames.end(), [](const bc::CanFrame& a, const bc::CanFrame& b) {
    return a.t_us < b.t_us;
  });

  bc::TransportParams params;
  params.own_address = kOwnAddress;
  params.max_sessions = 8;
  bc::TransportReassembler reassembler(params);
  bc::TransportOutput out;
  size_t bam_received = 0;
  bool bam_refused = false;
  (void)bam_frames;
  for (const bc::CanFrame& f : frames) {
    out.clear();
    const bool claimed = reassembler.push(f, out);
    const bc::J1939Id id = bc::decode_j1939_id(f.id);
    const uint32_t pf = (id.pgn >> 8) & 0xFF;
    FUZZ_CHECK(claimed == (f.extended && !f.remote && !f.error && (pf == 0xEC || pf == 0xEB)),
               "push() claimed a frame that is not TP.CM/TP.DT, or not one that is");
    FUZZ_CHECK(reassembler.active_sessions() <= params.max_sessions, "more sessions than max_sessions");
    for (const auto& m : out.messages) {
      FUZZ_CHECK(m.data.size() >= bc::kTpMinBytes && m.data.size() <= bc::kTpMaxBytes, "message size out of range");
      FUZZ_CHECK(m.t_us == f.t_us, "message not stamped with the frame that completed it");
      FUZZ_CHECK(m.pgn <= bc::kPgnMask, "PGN beyond 18 bits");
      if (m.source == kBamSource) {
        ++bam_received;
        FUZZ_CHECK(m.pgn == 0xFEE0 && m.destination == bc::kGlobalAddress && m.data == payload,
                   "the BAM arrived with other bytes");
      }
    }
    for (const auto& s : out.to_send) {
      const bc::J1939Id sid = bc::decode_j1939_id(s.id);
      FUZZ_CHECK(s.extended && s.len == 8 && ((sid.pgn >> 8) & 0xFF) == 0xEC && sid.source == kOwnAddress,
                 "the responder sent something other than a TP.CM from its own address");
    }
    for (const auto& issue : out.issues)
      if (issue.source == kBamSource && issue.kind == bc::TransportIssueKind::kTooManySessions) bam_refused = true;
  }
  out.clear();
  reassembler.poll(t_us + 10'000'000, out);
  FUZZ_CHECK(reassembler.active_sessions() == 0, "sessions left open after every timeout");
  FUZZ_CHECK(bam_received == 1 || (bam_received == 0 && bam_refused),
             "the BAM arrived " + std::to_string(bam_received) + " times");
  return 0;
}
