// The client's path-delay measurement: `ping` round trips on a real command
// channel (the server's CommandChannel on loopback), written into the
// recording as `# path SERIAL min_delay_us N` before the unit's rows.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "boomsense/client/client.hpp"
#include "boomsense/daemon/net.hpp"
#include "boomsense/protocol/datagram.hpp"
#include "boomsense/server/command_channel.hpp"
#include "loopback.hpp"

namespace bc = boomsense::client;
namespace bp = boomsense::protocol;
namespace bd = boomsense::daemon;

namespace {

// A UDP port whose TCP port + 1 is free too.
uint16_t free_port_pair() {
  for (int attempt = 0; attempt < 50; ++attempt) {
    const uint16_t port = boomsense::testing::free_udp_port();
    const int t = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in b = bd::make_endpoint(*bd::parse_ipv4("127.0.0.1"), static_cast<uint16_t>(port + 1));
    const bool ok = port < 65534 && ::bind(t, reinterpret_cast<sockaddr*>(&b), sizeof b) == 0;
    ::close(t);
    if (ok) return port;
  }
  return 0;
}

void send_udp(uint16_t port, const std::vector<uint8_t>& bytes) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  const sockaddr_in to = bd::make_endpoint(*bd::parse_ipv4("127.0.0.1"), port);
  ::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  ::close(fd);
}

}  // namespace

TEST(ClientPathDelay, GivenAServerAnsweringPingsThenThePathLineIsWrittenBeforeTheUnitsRowsAndOwnPongsAreNotShown) {
  const uint16_t port = free_port_pair();
  ASSERT_NE(port, 0);
  // GIVEN the server's real command channel on PORT+1
  boomsense::server::CommandChannel channel(
      bd::listen_tcp(*bd::parse_ipv4("127.0.0.1"), static_cast<uint16_t>(port + 1), 4), 4,
      [](std::string_view line) { return line == "ping" ? std::string("pong") : std::string("error: no"); });
  const auto base = std::filesystem::temp_directory_path() / ("bs_path_" + std::to_string(::getpid()));
  int fd = -1;
  const auto file = bp::create_new_file(base.string(), ".tsv", fd);
  bc::RecordingOutput output(fd, file.string(), 1'000'000);
  bc::ClientSettings s;
  s.servers.push_back(bc::make_server("127.0.0.1", std::to_string(port)));
  s.status_interval_us = 0;
  s.ping_interval_us = 20'000;
  s.usb_delay_us = 100;
  std::vector<std::string> messages;
  std::vector<bp::PathDelayComment> sunk;
  bd::SystemClock clock;
  bc::Client client(
      s, output, [&](std::string_view l) { messages.emplace_back(l); }, clock);
  client.set_path_sink([&](const bp::PathDelayComment& c) { sunk.push_back(c); });
  const auto turn = [&](int n) {
    for (int i = 0; i < n; ++i) {
      client.run_once(5);
      std::vector<pollfd> fds;
      channel.add_poll_fds(fds);
      ::poll(fds.data(), fds.size(), 5);
      channel.service(fds, 0, clock.monotonic_us());
    }
  };
  // WHEN pings run for a while, then the unit's first frames arrive
  turn(40);
  ASSERT_TRUE(client.path_delay_us(0).has_value()) << "no round trip measured";
  send_udp(port, boomsense::testing::datagram(1, 0, 0x123456, 1'700'000'000'000'000));
  send_udp(port, boomsense::testing::datagram(1, 1, 0x123456, 1'700'000'000'000'001));
  client.send_command("ping");  // the user's own ping
  turn(20);
  client.drain_and_flush();
  // THEN the recording has the path line first, then the rows
  std::ifstream in(file);
  std::string first, second;
  std::getline(in, first);
  std::getline(in, second);
  const auto c = bp::parse_path_comment(first);
  ASSERT_TRUE(c.has_value()) << first;
  EXPECT_EQ(c->serial, 0x123456u);
  EXPECT_GE(c->min_delay_us, 100) << "the USB delay is added";
  EXPECT_LT(c->min_delay_us, 100 + 20'000) << "loopback";
  bp::RecordingRow row;
  EXPECT_EQ(bp::parse_recording_row(second, row), bp::RowError::kOk) << second;
  ASSERT_FALSE(sunk.empty());
  EXPECT_EQ(sunk.front(), *c);
  // and only the user's pong was shown
  int pongs = 0;
  for (const auto& m : messages) pongs += m.find(": pong") != std::string::npos ? 1 : 0;
  EXPECT_EQ(pongs, 1);
  std::filesystem::remove(file);
}
