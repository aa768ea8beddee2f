#include "boomsense/server/forwarder.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace boomsense::server {

UdpSink::UdpSink(const sockaddr_in& destination) : destination_(destination) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("UDP socket: ") + std::strerror(errno));
  // Connected: the route is looked up once, not per datagram (perf showed
  // the per-send route lookup in the profile at 1 kHz).
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&destination_), sizeof destination_) != 0) {
    const int error = errno;
    ::close(fd_);
    throw std::runtime_error(std::string("UDP connect: ") + std::strerror(error));
  }
}

UdpSink::~UdpSink() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSink::send(const uint8_t* data, size_t size) {
  // A connected UDP socket reports an earlier ICMP "port unreachable" (a
  // client not listening) as ECONNREFUSED on the next send, which then did
  // not go out; the error is cleared by reporting it, so one retry sends.
  for (int attempt = 0; attempt < 3; ++attempt) {
    const ssize_t n = ::send(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(size)) return true;
    if (n < 0 && (errno == EINTR || errno == ECONNREFUSED)) continue;
    last_error_ = n < 0 ? errno : EMSGSIZE;
    return false;
  }
  last_error_ = ECONNREFUSED;
  return false;
}

Forwarder::Forwarder(DatagramSink& sink, uint32_t session_id, size_t packet_size)
    : sink_(sink), session_id_(session_id), records_per_datagram_(protocol::records_per_datagram(packet_size)) {
  if (records_per_datagram_ == 0)
    throw std::invalid_argument("packet size " + std::to_string(packet_size) + " is below the " +
                                std::to_string(protocol::kSingleFrameDatagramSize) + " bytes of a one-frame datagram");
  pending_.reserve(records_per_datagram_);
  buffer_.resize(protocol::kDatagramHeaderSize + records_per_datagram_ * protocol::kDatagramRecordSize);
}

void Forwarder::feed(const uint8_t* data, size_t size, int64_t read_time_us) {
  stats_.bytes_fed += size;
  decoder_.feed(data, size, [&](const protocol::ImuFrame& frame, size_t /*end_offset*/) {
    // Forward the verbatim bytes: re-encoding a decoded frame gives the same
    // 24 bytes (the checksum passed), without keeping pointers into `data`
    // (a frame may have been completed from the decoder's carry buffer).
    protocol::DatagramRecord record;
    record.send_time_us = read_time_us;
    protocol::encode_frame(frame, record.frame_bytes);
    pending_.push_back(record);
    if (pending_.size() == records_per_datagram_) flush();
  });
  flush();
}

void Forwarder::flush() {
  if (pending_.empty()) return;
  protocol::DatagramHeader header;
  header.session_id = session_id_;
  header.first_sequence = next_sequence_;
  header.record_count = static_cast<uint8_t>(pending_.size());
  const size_t n = protocol::encode_datagram(header, pending_.data(), pending_.size(), buffer_.data(), buffer_.size());
  // Sequence numbers advance whether or not the socket took the datagram, so
  // the client sees a drop here as a gap (a loss it can count).
  next_sequence_ += static_cast<uint32_t>(pending_.size());
  if (n != 0 && sink_.send(buffer_.data(), n)) {
    stats_.frames_sent += pending_.size();
    ++stats_.datagrams_sent;
  } else {
    stats_.frames_dropped += pending_.size();
    ++stats_.datagrams_dropped;
  }
  pending_.clear();
}

}  // namespace boomsense::server
