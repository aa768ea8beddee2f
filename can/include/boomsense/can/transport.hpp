// J1939-21 / ISO 11783-3 transport protocol: messages of 9..1785 bytes sent
// as a connection-management frame (TP.CM, PGN 0xEC00) and up to 255 data
// packets (TP.DT, PGN 0xEB00) of 7 bytes each.
//
//  * BAM (broadcast announce): TP.CM_BAM to the global address, then the data
//    packets, sequence numbers 1, 2, ... without handshake.
//  * RTS/CTS (destination-specific): TP.CM_RTS, the receiver answers CTS
//    (how many packets, from which number), the sender sends that window, ...,
//    the receiver acknowledges with TP.CM_EndOfMsgAck; either side may abort.
//
// The reassembler is purely reactive (after libcanard): frames in, completed
// messages, frames to send and issues out; time is the frame's time or an
// argument of poll(). Two roles at once:
//  * listener: reassembles every BAM and every RTS/CTS session it observes
//    between other nodes (what a logger or the cabin PC sees on the bus);
//  * responder (params.own_address set): answers an RTS addressed to it with
//    CTS windows and EndOfMsgAck, and aborts on timeout or bad sequence.
//
// Timeouts (J1939-21 5.10.2.4): T1 750 ms between data packets, T2 1250 ms
// after a CTS until data, T3 1250 ms after the last packet of a window (or
// the RTS) until the next CTS/EndOfMsgAck, T4 1050 ms after a hold CTS.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "boomsense/can/frame.hpp"

namespace boomsense::can {

inline constexpr uint32_t kPgnTpCm = 0xEC00;
inline constexpr uint32_t kPgnTpDt = 0xEB00;
inline constexpr uint8_t kTpRts = 16;
inline constexpr uint8_t kTpCts = 17;
inline constexpr uint8_t kTpEndOfMsgAck = 19;
inline constexpr uint8_t kTpBam = 32;
inline constexpr uint8_t kTpAbort = 255;
inline constexpr size_t kTpMinBytes = 9;
inline constexpr size_t kTpMaxBytes = 1785;  // 255 packets of 7 bytes
inline constexpr size_t kTpBytesPerPacket = 7;

// Connection abort reasons (J1939-21 Table 7, subset used here).
inline constexpr uint8_t kAbortAlreadyInSession = 1;
inline constexpr uint8_t kAbortNoResources = 2;
inline constexpr uint8_t kAbortTimeout = 3;
inline constexpr uint8_t kAbortBadSequence = 7;

struct TransportParams {
  int64_t t1_us = 750000;        // between data packets
  int64_t t2_us = 1250000;       // after a CTS until the first data packet
  int64_t t3_us = 1250000;       // after the RTS or a window's last packet until CTS/EndOfMsgAck
  int64_t t4_us = 1050000;       // after a hold CTS (0 packets) until the next CTS
  int own_address = -1;          // 0..253: answer RTS sessions to this address; -1: listen only
  uint8_t packets_per_cts = 16;  // window size this node asks for as responder (1..255)
  size_t max_sessions = 64;      // concurrent sessions kept; more are refused
  uint8_t cm_priority = 7;       // priority of the TP.CM frames this node sends
};

struct TransportMessage {
  int64_t t_us = 0;  // time of the frame that completed it
  uint32_t pgn = 0;  // the PGN carried (from the announcement)
  uint8_t source = 0;
  uint8_t destination = 0;  // 0xFF for BAM
  std::vector<uint8_t> data;
};

enum class TransportIssueKind : uint8_t {
  kTimeout,          // a session timed out (T1..T4) and was dropped
  kAbortReceived,    // a TP.CM_Abort ended a session
  kBadSequence,      // a data packet out of sequence; session dropped
  kBadAnnouncement,  // BAM/RTS with an impossible size or packet count, or a short TP.CM
  kSessionReplaced,  // a new BAM/RTS from the same source (to the same destination) replaced an open one
  kTooManySessions,  // refused: max_sessions open
  kUnexpectedData,   // a data packet or CTS without an open session
};
const char* to_string(TransportIssueKind kind) noexcept;

struct TransportIssue {
  TransportIssueKind kind{};
  int64_t t_us = 0;
  uint8_t source = 0;
  uint8_t destination = 0;
  uint32_t pgn = 0;  // 0 when unknown
};

struct TransportOutput {
  std::vector<TransportMessage> messages;
  std::vector<CanFrame> to_send;  // frames the responder wants on the bus
  std::vector<TransportIssue> issues;
  void clear() {
    messages.clear();
    to_send.clear();
    issues.clear();
  }
};

class TransportReassembler {
 public:
  explicit TransportReassembler(TransportParams params = {});

  // Feeds one received frame (timeouts up to frame.t_us are applied first).
  // Returns true if it was a transport frame (TP.CM or TP.DT), whether or not
  // it produced anything; other frames are left to the caller.
  bool push(const CanFrame& frame, TransportOutput& out);

  // Applies the timeouts up to now_us.
  void poll(int64_t now_us, TransportOutput& out);

  size_t active_sessions() const { return sessions_.size(); }
  const TransportParams& params() const { return params_; }

 private:
  struct Session {
    uint8_t source = 0;
    uint8_t destination = 0;
    uint32_t pgn = 0;
    bool bam = false;
    bool responder = false;              // this node answers with CTS/EndOfMsgAck
    uint8_t sender_window_limit = 0xFF;  // RTS byte 5: packets per CTS the sender allows
    size_t total_bytes = 0;
    uint8_t total_packets = 0;
    uint8_t next_seq = 1;     // next sequence number expected
    uint8_t window_last = 0;  // last sequence number of the current window
    int64_t deadline_us = 0;
    std::vector<uint8_t> data;
  };

  Session* find(uint8_t source, uint8_t destination);
  void erase(const Session* s);
  void on_cm(const CanFrame& frame, uint8_t source, uint8_t destination, TransportOutput& out);
  void on_dt(const CanFrame& frame, uint8_t source, uint8_t destination, TransportOutput& out);
  void open_session(const CanFrame& frame, uint8_t source, uint8_t destination, bool bam, TransportOutput& out);
  void send_cts(Session& s, int64_t t_us, TransportOutput& out);
  // The TP.CM answers of a responder, built as a sender builds them (below).
  void send_abort(uint8_t destination, uint32_t pgn, uint8_t reason, int64_t t_us, TransportOutput& out) const;
  uint8_t own_address() const { return static_cast<uint8_t>(params_.own_address); }

  TransportParams params_;
  std::vector<Session> sessions_;
};

// Sender side, for tests and the simulator: the frames of one message.
// BAM: the TP.CM_BAM then every data packet, gap_us apart (J1939-21: 50..200 ms).
std::vector<CanFrame> make_bam_frames(uint32_t pgn, uint8_t source, const std::vector<uint8_t>& data, int64_t t0_us,
                                      int64_t gap_us, uint8_t priority = 7);
// TP.CM_RTS from source to destination announcing data (max_per_cts = 0xFF: no limit).
CanFrame make_rts_frame(uint32_t pgn, uint8_t source, uint8_t destination, size_t size_bytes, uint8_t max_per_cts,
                        int64_t t_us, uint8_t priority = 7);
// TP.CM_CTS from `source` (the receiver) to `destination` (the sender).
CanFrame make_cts_frame(uint32_t pgn, uint8_t source, uint8_t destination, uint8_t packets, uint8_t next_seq,
                        int64_t t_us, uint8_t priority = 7);
// TP.CM_Abort from source to destination.
CanFrame make_abort_frame(uint32_t pgn, uint8_t source, uint8_t destination, uint8_t reason, int64_t t_us,
                          uint8_t priority = 7);
// TP.CM_EndOfMsgAck from `source` (the receiver) to `destination` (the sender).
CanFrame make_end_of_msg_ack_frame(uint32_t pgn, uint8_t source, uint8_t destination, size_t size_bytes,
                                   uint8_t packets, int64_t t_us, uint8_t priority = 7);
// Data packet `seq` (1-based) of `data`, the last one padded with 0xFF.
CanFrame make_dt_frame(uint8_t source, uint8_t destination, const std::vector<uint8_t>& data, uint8_t seq, int64_t t_us,
                       uint8_t priority = 7);

}  // namespace boomsense::can
