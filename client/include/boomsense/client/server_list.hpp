// The three ways of naming the servers (INTERFACES 5, design document
// 3.3.3): one `--server IP PORT`, `--count N` at a default address with ports
// rising by 2 (each server uses PORT for UDP and PORT+1 for TCP), or a file
// with `IP PORT` a line.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace boomsense::client {

struct ServerEndpoint {
  std::string ip;     // as written, dot-decimal
  in_addr address{};  // datagrams from any other source address are dropped
  uint16_t port = 0;  // UDP port the client binds; command channel on port+1

  friend bool operator==(const ServerEndpoint& a, const ServerEndpoint& b) { return a.ip == b.ip && a.port == b.port; }
};

// Throws std::invalid_argument ("IP 'x' is not ...") for a bad address or a
// port outside 1..65534.
ServerEndpoint make_server(const std::string& ip, const std::string& port);

// N servers at `ip`, ports base, base+2, ... Throws std::invalid_argument.
std::vector<ServerEndpoint> count_servers(int count, const std::string& ip, int base_port);

// `IP PORT` a line; blank lines and `#` comments (whole-line or trailing)
// are ignored. A bad line throws std::runtime_error "SOURCE:LINE: reason";
// so does a list without servers or with the same port twice.
std::vector<ServerEndpoint> parse_servers(std::string_view text, const std::string& source);
std::vector<ServerEndpoint> load_servers_file(const std::filesystem::path& path);

}  // namespace boomsense::client
