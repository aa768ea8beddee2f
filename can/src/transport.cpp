#include "boomsense/can/transport.hpp"

#include <algorithm>

#include "boomsense/can/j1939.hpp"

namespace boomsense::can {
namespace {

size_t packets_for(size_t bytes) noexcept { return (bytes + kTpBytesPerPacket - 1) / kTpBytesPerPacket; }

CanFrame make_frame(uint32_t pgn, uint8_t source, uint8_t destination, uint8_t priority, int64_t t_us) {
  return j1939_frame(J1939Id{priority, pgn, source, destination}, 8, t_us);
}

}  // namespace

const char* to_string(TransportIssueKind kind) noexcept {
  switch (kind) {
    case TransportIssueKind::kTimeout: return "transport session timed out";
    case TransportIssueKind::kAbortReceived: return "transport session aborted by a peer";
    case TransportIssueKind::kBadSequence: return "transport data packet out of sequence";
    case TransportIssueKind::kBadAnnouncement: return "transport announcement with impossible size";
    case TransportIssueKind::kSessionReplaced: return "transport session replaced by a new announcement";
    case TransportIssueKind::kTooManySessions: return "transport session refused: too many open";
    case TransportIssueKind::kUnexpectedData: return "transport frame without an open session";
  }
  return "unknown transport issue";
}

TransportReassembler::TransportReassembler(TransportParams params) : params_(params) {
  if (params_.packets_per_cts == 0) params_.packets_per_cts = 1;
}

TransportReassembler::Session* TransportReassembler::find(uint8_t source, uint8_t destination) {
  for (Session& s : sessions_)
    if (s.source == source && s.destination == destination) return &s;
  return nullptr;
}

void TransportReassembler::erase(const Session* s) { sessions_.erase(sessions_.begin() + (s - sessions_.data())); }

void TransportReassembler::send_abort(uint8_t destination, uint32_t pgn, uint8_t reason, int64_t t_us,
                                      TransportOutput& out) const {
  out.to_send.push_back(make_abort_frame(pgn, own_address(), destination, reason, t_us, params_.cm_priority));
}

void TransportReassembler::send_cts(Session& s, int64_t t_us, TransportOutput& out) {
  const auto remaining = static_cast<uint8_t>(s.total_packets - s.next_seq + 1);
  const uint8_t n = std::min({remaining, params_.packets_per_cts, s.sender_window_limit});
  s.window_last = static_cast<uint8_t>(s.next_seq + n - 1);
  out.to_send.push_back(make_cts_frame(s.pgn, own_address(), s.source, n, s.next_seq, t_us, params_.cm_priority));
  s.deadline_us = t_us + params_.t2_us;
}

void TransportReassembler::poll(int64_t now_us, TransportOutput& out) {
  for (size_t i = 0; i < sessions_.size();) {
    Session& s = sessions_[i];
    if (now_us > s.deadline_us) {
      out.issues.push_back({TransportIssueKind::kTimeout, now_us, s.source, s.destination, s.pgn});
      if (s.responder) {
        send_abort(s.source, s.pgn, kAbortTimeout, now_us, out);
      }
      sessions_.erase(sessions_.begin() + static_cast<std::ptrdiff_t>(i));
    } else {
      ++i;
    }
  }
}

bool TransportReassembler::push(const CanFrame& frame, TransportOutput& out) {
  if (!frame.extended || frame.remote || frame.error || frame.fd) return false;
  const J1939Id id = decode_j1939_id(frame.id);
  if (id.pgn != kPgnTpCm && id.pgn != kPgnTpDt) return false;
  poll(frame.t_us, out);
  if (frame.len < 8) {
    // J1939-21 transport frames always carry 8 bytes.
    out.issues.push_back({TransportIssueKind::kBadAnnouncement, frame.t_us, id.source, id.destination, 0});
    return true;
  }
  if (id.pgn == kPgnTpCm)
    on_cm(frame, id.source, id.destination, out);
  else
    on_dt(frame, id.source, id.destination, out);
  return true;
}

void TransportReassembler::open_session(const CanFrame& frame, uint8_t source, uint8_t destination, bool bam,
                                        TransportOutput& out) {
  const uint32_t pgn = get_pgn(&frame.data[5]);
  const size_t size = static_cast<size_t>(frame.data[1]) | (static_cast<size_t>(frame.data[2]) << 8);
  const uint8_t packets = frame.data[3];
  // The PGN field is 3 bytes, a PGN 18 bits: a wider one is no J1939 PGN
  // (fuzz_j1939_transport: such a message was delivered as PGN 0x1FFFFFF).
  if (size < kTpMinBytes || size > kTpMaxBytes || packets != packets_for(size) || pgn > kPgnMask ||
      (bam && destination != kGlobalAddress) || (!bam && destination == kGlobalAddress)) {
    out.issues.push_back({TransportIssueKind::kBadAnnouncement, frame.t_us, source, destination, pgn});
    return;
  }
  const bool responder = !bam && params_.own_address >= 0 && destination == params_.own_address;
  if (Session* old = find(source, destination)) {
    out.issues.push_back({TransportIssueKind::kSessionReplaced, frame.t_us, source, destination, old->pgn});
    erase(old);
  }
  if (sessions_.size() >= params_.max_sessions) {
    out.issues.push_back({TransportIssueKind::kTooManySessions, frame.t_us, source, destination, pgn});
    if (responder) {
      send_abort(source, pgn, kAbortNoResources, frame.t_us, out);
    }
    return;
  }
  Session s;
  s.source = source;
  s.destination = destination;
  s.pgn = pgn;
  s.bam = bam;
  s.responder = responder;
  s.total_bytes = size;
  s.total_packets = packets;
  s.next_seq = 1;
  s.window_last = packets;  // until a CTS says otherwise (a listener may miss it)
  s.sender_window_limit = bam ? 0xFF : (frame.data[4] == 0 ? 0xFF : frame.data[4]);
  s.data.assign(static_cast<size_t>(packets) * kTpBytesPerPacket, 0xFF);
  s.deadline_us = frame.t_us + (bam ? params_.t1_us : params_.t3_us);
  sessions_.push_back(std::move(s));
  if (responder) send_cts(sessions_.back(), frame.t_us, out);
}

void TransportReassembler::on_cm(const CanFrame& frame, uint8_t source, uint8_t destination, TransportOutput& out) {
  switch (frame.data[0]) {
    case kTpBam: open_session(frame, source, destination, true, out); return;
    case kTpRts: open_session(frame, source, destination, false, out); return;
    case kTpCts: {
      // From the receiver (source) to the data sender (destination).
      Session* s = find(destination, source);
      if (s == nullptr || s->bam || s->responder) {
        if (s == nullptr)
          out.issues.push_back(
              {TransportIssueKind::kUnexpectedData, frame.t_us, source, destination, get_pgn(&frame.data[5])});
        return;
      }
      const uint8_t n = frame.data[1];
      const uint8_t next = frame.data[2];
      if (n == 0) {
        s->deadline_us = frame.t_us + params_.t4_us;  // hold the connection open
        return;
      }
      if (next == 0 || next > s->total_packets) {
        out.issues.push_back({TransportIssueKind::kBadSequence, frame.t_us, s->source, s->destination, s->pgn});
        erase(s);
        return;
      }
      s->next_seq = next;  // may go back: the receiver asks for a retransmission
      s->window_last = static_cast<uint8_t>(std::min<int>(next + n - 1, s->total_packets));
      s->deadline_us = frame.t_us + params_.t2_us;
      return;
    }
    case kTpEndOfMsgAck: {
      // The message was completed at its last packet; just close what is left.
      if (Session* s = find(destination, source)) erase(s);
      return;
    }
    case kTpAbort: {
      Session* s = find(source, destination);
      if (s == nullptr) s = find(destination, source);
      if (s != nullptr) {
        out.issues.push_back({TransportIssueKind::kAbortReceived, frame.t_us, s->source, s->destination, s->pgn});
        erase(s);
      }
      return;
    }
    default: return;  // other control bytes (extended TP, reserved): not ours
  }
}

void TransportReassembler::on_dt(const CanFrame& frame, uint8_t source, uint8_t destination, TransportOutput& out) {
  Session* s = find(source, destination);
  if (s == nullptr) {
    out.issues.push_back({TransportIssueKind::kUnexpectedData, frame.t_us, source, destination, 0});
    return;
  }
  const uint8_t seq = frame.data[0];
  if (seq != s->next_seq || seq > s->window_last) {
    out.issues.push_back({TransportIssueKind::kBadSequence, frame.t_us, s->source, s->destination, s->pgn});
    if (s->responder) {
      send_abort(s->source, s->pgn, kAbortBadSequence, frame.t_us, out);
    }
    erase(s);
    return;
  }
  std::copy(frame.data.begin() + 1, frame.data.begin() + 8,
            s->data.begin() + static_cast<std::ptrdiff_t>((seq - 1) * kTpBytesPerPacket));
  if (seq == s->total_packets) {
    TransportMessage m;
    m.t_us = frame.t_us;
    m.pgn = s->pgn;
    m.source = s->source;
    m.destination = s->destination;
    m.data.assign(s->data.begin(), s->data.begin() + static_cast<std::ptrdiff_t>(s->total_bytes));
    if (s->responder) {
      out.to_send.push_back(make_end_of_msg_ack_frame(s->pgn, own_address(), s->source, s->total_bytes,
                                                      s->total_packets, frame.t_us, params_.cm_priority));
    }
    out.messages.push_back(std::move(m));
    erase(s);
    return;
  }
  s->next_seq = static_cast<uint8_t>(seq + 1);
  if (seq == s->window_last) {
    if (s->responder)
      send_cts(*s, frame.t_us, out);
    else
      s->deadline_us = frame.t_us + params_.t3_us;
  } else {
    s->deadline_us = frame.t_us + params_.t1_us;
  }
}

std::vector<CanFrame> make_bam_frames(uint32_t pgn, uint8_t source, const std::vector<uint8_t>& data, int64_t t0_us,
                                      int64_t gap_us, uint8_t priority) {
  std::vector<CanFrame> frames;
  CanFrame cm = make_frame(kPgnTpCm, source, kGlobalAddress, priority, t0_us);
  const size_t packets = packets_for(data.size());
  cm.data[0] = kTpBam;
  cm.data[1] = static_cast<uint8_t>(data.size() & 0xFF);
  cm.data[2] = static_cast<uint8_t>((data.size() >> 8) & 0xFF);
  cm.data[3] = static_cast<uint8_t>(packets);
  cm.data[4] = 0xFF;
  put_pgn(&cm.data[5], pgn);
  frames.push_back(cm);
  for (size_t seq = 1; seq <= packets && seq <= 255; ++seq)
    frames.push_back(make_dt_frame(source, kGlobalAddress, data, static_cast<uint8_t>(seq),
                                   t0_us + static_cast<int64_t>(seq) * gap_us, priority));
  return frames;
}

CanFrame make_rts_frame(uint32_t pgn, uint8_t source, uint8_t destination, size_t size_bytes, uint8_t max_per_cts,
                        int64_t t_us, uint8_t priority) {
  CanFrame f = make_frame(kPgnTpCm, source, destination, priority, t_us);
  f.data[0] = kTpRts;
  f.data[1] = static_cast<uint8_t>(size_bytes & 0xFF);
  f.data[2] = static_cast<uint8_t>((size_bytes >> 8) & 0xFF);
  f.data[3] = static_cast<uint8_t>(packets_for(size_bytes) & 0xFF);
  f.data[4] = max_per_cts;
  put_pgn(&f.data[5], pgn);
  return f;
}

CanFrame make_cts_frame(uint32_t pgn, uint8_t source, uint8_t destination, uint8_t packets, uint8_t next_seq,
                        int64_t t_us, uint8_t priority) {
  CanFrame f = make_frame(kPgnTpCm, source, destination, priority, t_us);
  f.data[0] = kTpCts;
  f.data[1] = packets;
  f.data[2] = next_seq;
  f.data[3] = 0xFF;
  f.data[4] = 0xFF;
  put_pgn(&f.data[5], pgn);
  return f;
}

CanFrame make_abort_frame(uint32_t pgn, uint8_t source, uint8_t destination, uint8_t reason, int64_t t_us,
                          uint8_t priority) {
  CanFrame f = make_frame(kPgnTpCm, source, destination, priority, t_us);
  f.data[0] = kTpAbort;
  f.data[1] = reason;
  f.data[2] = f.data[3] = f.data[4] = 0xFF;
  put_pgn(&f.data[5], pgn);
  return f;
}

CanFrame make_end_of_msg_ack_frame(uint32_t pgn, uint8_t source, uint8_t destination, size_t size_bytes,
                                   uint8_t packets, int64_t t_us, uint8_t priority) {
  CanFrame f = make_frame(kPgnTpCm, source, destination, priority, t_us);
  f.data[0] = kTpEndOfMsgAck;
  f.data[1] = static_cast<uint8_t>(size_bytes & 0xFF);
  f.data[2] = static_cast<uint8_t>((size_bytes >> 8) & 0xFF);
  f.data[3] = packets;
  f.data[4] = 0xFF;
  put_pgn(&f.data[5], pgn);
  return f;
}

CanFrame make_dt_frame(uint8_t source, uint8_t destination, const std::vector<uint8_t>& data, uint8_t seq, int64_t t_us,
                       uint8_t priority) {
  CanFrame f = make_frame(kPgnTpDt, source, destination, priority, t_us);
  f.data[0] = seq;
  for (size_t i = 0; i < kTpBytesPerPacket; ++i) {
    const size_t k = (static_cast<size_t>(seq) - 1) * kTpBytesPerPacket + i;
    f.data[1 + i] = (seq >= 1 && k < data.size()) ? data[k] : 0xFF;
  }
  return f;
}

}  // namespace boomsense::can
