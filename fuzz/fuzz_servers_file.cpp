// The client's servers file (client/server_list.hpp), `IP PORT` a line, on
// arbitrary text.
// Properties:
//  * an error is a one-line ParseError naming the file, its line (if any)
//    in the input;
//  * an accepted list is not empty, its ports are distinct and in 1..65534,
//    its addresses dot-decimal IPv4;
//  * the list written back as `IP PORT` lines parses to the same list.
#include <arpa/inet.h>

#include <cstddef>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "boomsense/client/server_list.hpp"
#include "boomsense/protocol/files.hpp"
#include "fuzz_support.hpp"

namespace bcl = boomsense::client;

namespace {

void check_accepted(const std::vector<bcl::ServerEndpoint>& servers) {
  FUZZ_CHECK(!servers.empty(), "an empty list accepted");
  std::set<uint16_t> ports;
  std::string written;
  for (const auto& s : servers) {
    FUZZ_CHECK(s.port >= 1 && s.port <= 65534, "a port outside 1..65534");
    FUZZ_CHECK(ports.insert(s.port).second, "a port listed twice");
    char dotted[INET_ADDRSTRLEN];
    FUZZ_CHECK(inet_ntop(AF_INET, &s.address, dotted, sizeof dotted) != nullptr, "an address that does not print");
    in_addr again{};
    FUZZ_CHECK(inet_pton(AF_INET, s.ip.c_str(), &again) == 1 && again.s_addr == s.address.s_addr,
               "the address is not the IP as written: " + s.ip);
    written += s.ip + " " + std::to_string(s.port) + "\n";
  }
  const auto back = bcl::parse_servers(written, "written");
  FUZZ_CHECK(back == servers, "the list written back parses to another list");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return boomsense::fuzz::text_reader_target<boomsense::protocol::ParseError>("servers.txt", data, size,
                                                                              bcl::parse_servers, check_accepted);
}
