// The server's TOML config (server/config.hpp): every key known, every value
// checked, FILE:LINE on anything else (issue 24 item 3).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "boomsense/protocol/files.hpp"
#include "boomsense/server/config.hpp"
#include "error_message.hpp"

namespace bs = boomsense::server;

namespace {
std::string error_of(const std::string& toml) {
  return boomsense::testing::error_message<boomsense::protocol::ParseError>([&] { bs::parse_server_config(toml, "server.toml"); });
}
}  // namespace

TEST(ServerConfig, GivenEveryKeyThenEachValueIsRead) {
  const bs::ServerConfigFile c = bs::parse_server_config(
      "client_ip = \"192.168.1.2\"\nport = 50000\ndevice = \"/dev/ttyACM0\"\nbaud = 115200\npacket_size = 264\n"
      "command_address = \"192.168.1.10\"\nreopen_interval_s = 0.25\nmax_connections = 8\nidle_timeout_s = 30\n",
      "server.toml");
  EXPECT_EQ(c.client_ip, "192.168.1.2");
  EXPECT_EQ(c.port, "50000");
  EXPECT_EQ(c.device, "/dev/ttyACM0");
  EXPECT_EQ(c.baud, "115200");
  EXPECT_EQ(c.packet_size, "264");
  EXPECT_EQ(c.command_address, "192.168.1.10");
  EXPECT_DOUBLE_EQ(*c.reopen_interval_s, 0.25);
  EXPECT_EQ(c.max_connections, 8u);
  EXPECT_DOUBLE_EQ(*c.idle_timeout_s, 30.0);
  EXPECT_FALSE(bs::parse_server_config("# nothing\n", "server.toml").command_address);
}

TEST(ServerConfig, GivenATypoOfAKeyThenItsLineAndTheKeyItMeantAreNamed) {
  // The threat model's own mitigation: a typo used to leave the channel on 0.0.0.0.
  EXPECT_EQ(error_of("port = 50000\ncomand_address = \"127.0.0.1\"\n"),
            "server.toml:2: unknown key 'comand_address': did you mean 'command_address'? (the keys: client_ip, "
            "port, device, baud, packet_size, command_address, reopen_interval_s, max_connections, idle_timeout_s)");
  EXPECT_NE(error_of("[server]\nport = 1\n").find("server.toml:1: unknown key 'server'"), std::string::npos);
  EXPECT_EQ(error_of("zzz = 1\n").find("did you mean"), std::string::npos);
}

TEST(ServerConfig, GivenValuesThatCannotWorkThenEachIsRefusedWithItsLine) {
  for (const auto& [toml, needle] : std::vector<std::pair<std::string, std::string>>{
           {"client_ip = \"192.168.1\"\n", "server.toml:1: client_ip must be a dot-decimal IPv4 address"},
           {"command_address = 0\n", "server.toml:1: command_address must be a dot-decimal IPv4 address"},
           {"port = 65535\n", "server.toml:1: port must be an integer 1..65534"},
           {"port = \"50000\"\n", "server.toml:1: port must be an integer 1..65534"},
           {"device = \"\"\n", "server.toml:1: device must be a non-empty string"},
           {"baud = 12345\n", "server.toml:1: baud 12345 is not a standard rate"},
           {"packet_size = 10\n", "server.toml:1: packet_size must be an integer 44..65507"},
           {"reopen_interval_s = 0\n", "server.toml:1: reopen_interval_s must be a number in 0.001..0.5"},
           {"reopen_interval_s = nan\n", "server.toml:1: reopen_interval_s must be a number"},
           {"max_connections = 2000\n", "server.toml:1: max_connections must be an integer 1..1024"},
           {"idle_timeout_s = inf\n", "server.toml:1: idle_timeout_s must be a number in 0.1..86400"},
           {"port = \n", "server.toml:1: "},
       }) {
    EXPECT_EQ(error_of(toml).rfind(needle, 0), 0u) << toml << " -> " << error_of(toml);
  }
}

TEST(ServerConfig, GivenTheShippedExampleThenItParses) {
  std::ifstream in(BOOMSENSE_SERVER_TOML);
  std::stringstream text;
  text << in.rdbuf();
  ASSERT_FALSE(text.str().empty());
  const bs::ServerConfigFile c = bs::parse_server_config(text.str(), "server-imu1.toml");
  EXPECT_EQ(c.device, "/dev/boomsense/imu1");
  EXPECT_EQ(c.port, "50000");
}
