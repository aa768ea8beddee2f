// The crane ECU's reference joint values (INTERFACES section 3): by default
// identifier 0x0CFF1080 (priority 3, PGN 0xFF10, source address 0x80), eight
// bytes: q1, q2, q3 int16 LE at 1e-4 rad per bit, q4 uint16 LE at 1 mm per bit.
//
// The layout is configurable (identifier parts, length, each signal's byte
// offset, width, signedness, scale and offset). A layout longer than 8 bytes
// arrives through the transport protocol (BAM or RTS/CTS), which the decoder
// reassembles itself.
//
// Matching: a single frame must carry the whole identifier (extended, same
// priority, PGN and source address); a transported message must carry the
// same PGN from the same source address. The same PGN from another source is
// another device. Every other frame is ignored and counted, never an error.
//
// Decoded values are a crane::JointReference (time in seconds on the cabin
// clock, joints in rad and m): the one reference type of the project.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boomsense/can/candump.hpp"
#include "boomsense/can/frame.hpp"
#include "boomsense/can/transport.hpp"
#include "boomsense/crane/joint_reference.hpp"

namespace boomsense::can {

struct SignalLayout {
  bool present = true;
  uint16_t start_byte = 0;  // offset in the message
  uint8_t width_bytes = 2;  // 1, 2 or 4, little-endian
  bool is_signed = true;
  double scale = 1e-4;  // SI units per bit (rad or m)
  double offset = 0.0;  // SI units added after scaling
};

struct ReferenceLayout {
  uint8_t priority = 3;
  uint32_t pgn = 0xFF10;
  uint8_t source = 0x80;
  uint16_t length_bytes = 8;                         // > 8: sent with the transport protocol
  SignalLayout q1_rad{true, 0, 2, true, 1e-4, 0.0};  // slew, DH theta1
  SignalLayout q2_rad{true, 2, 2, true, 1e-4, 0.0};  // lift, DH theta2
  SignalLayout q3_rad{true, 4, 2, true, 1e-4, 0.0};  // transfer, DH theta3
  SignalLayout q4_m{true, 6, 2, false, 1e-3, 0.0};   // extension, DH d4 (whole distance)

  // The 29-bit identifier a single-frame reference carries.
  uint32_t identifier() const noexcept;
};

// Throws std::invalid_argument naming the bad field if a signal does not fit
// the message, a width is not 1/2/4, or the PGN/priority is out of range.
void validate(const ReferenceLayout& layout);

// Reads table [can.reference] of a TOML document (the crane TOML); missing
// keys keep the defaults, a missing table gives the default layout.
//   [can.reference]
//   priority = 3
//   pgn = 0xFF10
//   source_address = 0x80
//   length = 8
//   [can.reference.q2]            # q1, q2, q3, q4
//   start_byte = 2
//   width = 2
//   signed = true
//   scale = 1e-4                  # rad (q1..q3) or m (q4) per bit
//   offset = 0.0
//   present = true
// Throws std::runtime_error "WHERE: reason" on a bad document or value.
ReferenceLayout parse_reference_layout_toml(std::string_view toml_text, std::string_view where);
// The same reader for any table `can.<table>` of the crane TOML (the pose
// output uses `can.output`), starting from `defaults`.
ReferenceLayout parse_layout_table(std::string_view toml_text, std::string_view where, std::string_view table,
                                   const ReferenceLayout& defaults);
// The same from a file (the crane TOML). Throws std::runtime_error "PATH: ..."
// when it cannot be read or the table is bad.
ReferenceLayout load_reference_layout(const std::filesystem::path& crane_toml);

// Decodes the signals of one message payload (no matching); nullopt if
// shorter than the layout. t_us is the frame's receive time; the sample's
// time is t_us * 1e-6 s. A signal the layout marks absent is NaN.
std::optional<crane::JointReference> decode_reference_payload(const ReferenceLayout& layout, const uint8_t* data,
                                                              size_t len, int64_t t_us);
// The payload of joints `q` under `layout` (for tests and the simulator);
// values are rounded and saturated.
std::vector<uint8_t> encode_reference_payload(const ReferenceLayout& layout, const crane::JointState& q);

struct ReferenceStats {
  uint64_t frames = 0;        // frames pushed
  uint64_t matched = 0;       // reference messages decoded
  uint64_t ignored = 0;       // other identifiers (incl. same PGN from another source)
  uint64_t wrong_length = 0;  // the reference identifier with too few bytes
  uint64_t transport_issues = 0;
};

class ReferenceDecoder {
 public:
  explicit ReferenceDecoder(ReferenceLayout layout = {}, TransportParams transport = {});

  // Feeds one frame; returns the sample when it completed a reference message.
  // Frames the transport responder wants to send are appended to `to_send` if given.
  std::optional<crane::JointReference> push(const CanFrame& frame, std::vector<CanFrame>* to_send = nullptr);

  const ReferenceStats& stats() const { return stats_; }
  const ReferenceLayout& layout() const { return layout_; }

 private:
  ReferenceLayout layout_;
  uint32_t identifier_ = 0;
  TransportReassembler transport_;
  TransportOutput tp_out_;
  ReferenceStats stats_;
};

// A whole CAN log's reference.
struct ReferenceLog {
  crane::JointReferenceSeries series;  // sorted by time, one sample per instant
  ReferenceStats stats;
  uint64_t lines_bad = 0;      // unparsable lines (skipped)
  std::string first_bad_line;  // "PATH:LINE: reason" of the first one
  uint64_t out_of_order = 0;   // samples earlier than the one before them in the file
  uint64_t duplicates = 0;     // samples at the time of another (a line logged twice), dropped
};

// Reads a `candump -l` log. Throws std::runtime_error with a one-line reason
// naming the file: unreadable, or no reference message in it.
ReferenceLog load_reference_log(const std::filesystem::path& path, const ReferenceLayout& layout = {},
                                CandumpBadLine policy = CandumpBadLine::kSkipAndCount);

}  // namespace boomsense::can
