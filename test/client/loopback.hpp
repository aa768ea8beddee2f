// What the client's socket tests send from: a free UDP port on loopback and
// a one-frame datagram (a unit's frame lying still, z up).
#pragma once

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <vector>

#include "boomsense/daemon/net.hpp"
#include "boomsense/protocol/datagram.hpp"

namespace boomsense::testing {

// A UDP port on 127.0.0.1 that was free a moment ago (bound, read, closed).
inline uint16_t free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a = daemon::make_endpoint(*daemon::parse_ipv4("127.0.0.1"), 0);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

inline std::vector<uint8_t> datagram(uint32_t session, uint32_t seq, uint32_t serial, int64_t send_us) {
  protocol::ImuFrame f;
  f.serial = serial;
  f.accel_raw[2] = 4096;
  f.device_us = seq * 1000;
  protocol::DatagramRecord r;
  r.send_time_us = send_us;
  protocol::encode_frame(f, r.frame_bytes);
  std::vector<uint8_t> out(protocol::kSingleFrameDatagramSize);
  protocol::encode_datagram({session, seq, 1}, &r, 1, out.data(), out.size());
  return out;
}

}  // namespace boomsense::testing
