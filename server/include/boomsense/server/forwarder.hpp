// Bytes from the serial line -> checked frames -> UDP datagrams (version 1,
// docs/protocol.md). Each accepted frame is stamped with the time its bytes
// were read and gets the next sequence number of this server session.
//
// Batching: with a PACKET_SIZE that holds more than one record, the frames
// completed by ONE read are packed together; the forwarder never waits for
// more frames, so batching adds no latency.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "boomsense/protocol/datagram.hpp"
#include "boomsense/protocol/frame_decoder.hpp"

namespace boomsense::server {

// Where datagrams go. send() must never block; it returns false when the
// datagram was dropped (socket buffer full, no route, ...).
class DatagramSink {
 public:
  virtual ~DatagramSink() = default;
  virtual bool send(const uint8_t* data, size_t size) = 0;
};

// Nonblocking UDP to one address from an ephemeral port (a connected
// socket). A client that is not listening costs nothing but the datagram.
class UdpSink final : public DatagramSink {
 public:
  explicit UdpSink(const sockaddr_in& destination);
  ~UdpSink() override;
  UdpSink(const UdpSink&) = delete;
  UdpSink& operator=(const UdpSink&) = delete;
  bool send(const uint8_t* data, size_t size) override;
  int last_error() const { return last_error_; }

 private:
  sockaddr_in destination_;
  int fd_ = -1;
  int last_error_ = 0;
};

struct ForwarderStats {
  uint64_t frames_sent = 0;     // frames in datagrams the socket accepted
  uint64_t frames_dropped = 0;  // frames in datagrams the socket refused
  uint64_t datagrams_sent = 0;
  uint64_t datagrams_dropped = 0;  // send errors: datagrams the socket refused
  uint64_t bytes_fed = 0;          // bytes read from the line
};

class Forwarder {
 public:
  // packet_size: the largest datagram in bytes (>= kSingleFrameDatagramSize).
  Forwarder(DatagramSink& sink, uint32_t session_id, size_t packet_size);

  // Feeds bytes read from the line at `read_time_us` (CLOCK_REALTIME, us):
  // every frame they complete is stamped with that time and sent.
  void feed(const uint8_t* data, size_t size, int64_t read_time_us);

  // After the device was reopened: a partial frame is dropped.
  void reset_decoder() { decoder_.reset(); }

  const protocol::FrameDecoderStats& decoder_stats() const { return decoder_.stats(); }
  const ForwarderStats& stats() const { return stats_; }
  uint32_t session_id() const { return session_id_; }
  uint32_t next_sequence() const { return next_sequence_; }
  size_t records_per_datagram() const { return records_per_datagram_; }

 private:
  void flush();

  DatagramSink& sink_;
  uint32_t session_id_;
  uint32_t next_sequence_ = 0;
  size_t records_per_datagram_;
  protocol::FrameDecoder decoder_;
  std::vector<protocol::DatagramRecord> pending_;
  std::vector<uint8_t> buffer_;
  ForwarderStats stats_;
};

}  // namespace boomsense::server
