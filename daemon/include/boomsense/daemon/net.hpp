// IPv4 helpers shared by the server and the client.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <optional>
#include <string>

namespace boomsense::daemon {

// Dot-decimal IPv4 address ("192.168.1.10"), strictly: no host names.
std::optional<in_addr> parse_ipv4(const std::string& text);
// A port 1..65535 in decimal, nothing else on the line.
std::optional<uint16_t> parse_port(const std::string& text);
std::string format_endpoint(const sockaddr_in& address);
sockaddr_in make_endpoint(in_addr address, uint16_t port);

// Listening TCP socket, nonblocking, SO_REUSEADDR. Throws std::runtime_error.
int listen_tcp(in_addr address, uint16_t port, int backlog);

}  // namespace boomsense::daemon
