// The server's TOML config (server/config.hpp, issue 24) on arbitrary text.
// Properties:
//  * an error is a one-line ParseError naming the file, its line (if any)
//    in the input; nothing but a ParseError escapes;
//  * every accepted value is one the server can use: client_ip and
//    command_address dot-decimal IPv4, port 1..65534, a non-empty device, a
//    standard baud rate, packet_size 44..65507, the intervals and the
//    connection limit in their ranges.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "boomsense/daemon/net.hpp"
#include "boomsense/protocol/files.hpp"
#include "boomsense/server/config.hpp"
#include "boomsense/server/serial_line.hpp"
#include "fuzz_support.hpp"

namespace bs = boomsense::server;

namespace {

void check_accepted(const bs::ServerConfigFile& c) {
  if (c.client_ip) FUZZ_CHECK(boomsense::daemon::parse_ipv4(*c.client_ip).has_value(), "client_ip not IPv4");
  if (c.command_address)
    FUZZ_CHECK(boomsense::daemon::parse_ipv4(*c.command_address).has_value(), "command_address not IPv4");
  if (c.port) {
    const long p = std::stol(*c.port);
    FUZZ_CHECK(p >= 1 && p <= 65534, "port outside 1..65534: " + *c.port);
  }
  if (c.device) FUZZ_CHECK(!c.device->empty(), "an empty device");
  if (c.baud) {
    const long b = std::stol(*c.baud);
    FUZZ_CHECK(b >= 1 && b <= 4'000'000 && bs::baud_to_speed(static_cast<uint32_t>(b)).has_value(),
               "baud not a standard rate: " + *c.baud);
  }
  if (c.packet_size) {
    const long p = std::stol(*c.packet_size);
    FUZZ_CHECK(p >= 44 && p <= 65507, "packet_size outside 44..65507: " + *c.packet_size);
  }
  if (c.reopen_interval_s)
    FUZZ_CHECK(std::isfinite(*c.reopen_interval_s) && *c.reopen_interval_s >= 0.001 && *c.reopen_interval_s <= 0.5,
               "reopen_interval_s outside 0.001..0.5");
  if (c.idle_timeout_s)
    FUZZ_CHECK(std::isfinite(*c.idle_timeout_s) && *c.idle_timeout_s >= 0.1 && *c.idle_timeout_s <= 86400.0,
               "idle_timeout_s outside 0.1..86400");
  if (c.max_connections) FUZZ_CHECK(*c.max_connections >= 1 && *c.max_connections <= 1024, "max_connections");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return boomsense::fuzz::text_reader_target<boomsense::protocol::ParseError>("server.toml", data, size,
                                                                              bs::parse_server_config, check_accepted);
}
