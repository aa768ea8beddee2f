// Client loop on real UDP sockets (loopback): source filter, duplicate
// suppression, loss counting, malformed datagrams, and the recording rows.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "boomsense/client/client.hpp"
#include "boomsense/daemon/net.hpp"
#include "boomsense/protocol/datagram.hpp"
#include "loopback.hpp"

namespace bc = boomsense::client;
namespace bp = boomsense::protocol;
namespace bd = boomsense::daemon;

namespace {

using boomsense::testing::datagram;
using boomsense::testing::free_udp_port;

// Sends from `source` (127.0.0.1 or another loopback address) to 127.0.0.1:port.
void send_from(const char* source, uint16_t port, const std::vector<uint8_t>& bytes) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in local = bd::make_endpoint(*bd::parse_ipv4(source), 0);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof local), 0);
  sockaddr_in to = bd::make_endpoint(*bd::parse_ipv4("127.0.0.1"), port);
  ASSERT_EQ(::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
            static_cast<ssize_t>(bytes.size()));
  ::close(fd);
}

struct Rig {
  explicit Rig(int64_t min_turn_us = 0) : port(free_udp_port()) {
    path =
        std::filesystem::temp_directory_path() / ("bs_client_" + std::to_string(getpid()) + "_" + std::to_string(port));
    int fd = -1;
    file = bp::create_new_file(path.string(), ".tsv", fd);
    output = std::make_unique<bc::RecordingOutput>(fd, file.string(), 200'000);
    bc::ClientSettings s;
    s.servers.push_back(bc::make_server("127.0.0.1", std::to_string(port)));
    s.command_channels = false;
    s.status_interval_us = 0;
    s.min_turn_us = min_turn_us;
    client = std::make_unique<bc::Client>(
        s, *output, [this](std::string_view l) { messages.emplace_back(l); }, clock);
  }
  ~Rig() { std::filesystem::remove(file); }
  std::vector<bp::RecordingRow> rows() {
    for (int i = 0; i < 5; ++i) client->run_once(20);
    client->drain_and_flush();
    std::vector<bp::RecordingRow> out;
    bp::RecordingReader reader(file);
    while (auto r = reader.next()) out.push_back(*r);
    return out;
  }
  uint16_t port;
  std::filesystem::path path, file;
  bd::ManualClock clock;
  std::unique_ptr<bc::RecordingOutput> output;
  std::unique_ptr<bc::Client> client;
  std::vector<std::string> messages;
};

}  // namespace

TEST(ClientLoop, GivenADatagramFromTheServer_ThenOneRowWithItsStampsIsRecorded) {
  Rig rig;
  send_from("127.0.0.1", rig.port, datagram(1, 0, 0xABCDEF, 1'700'000'000'654'321));
  const auto rows = rig.rows();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].frame.serial, 0xABCDEFu);
  EXPECT_EQ(rows[0].send_time_us, 1'700'000'000'654'321);
  EXPECT_GT(rows[0].recv_time_us, 1'600'000'000'000'000);  // kernel stamp, CLOCK_REALTIME
}

TEST(ClientLoop, GivenASpoofedSourceAddress_ThenTheDatagramIsCountedAndNotRecorded) {
  Rig rig;
  send_from("127.0.0.2", rig.port, datagram(1, 0, 0x222222, 1));
  send_from("127.0.0.1", rig.port, datagram(1, 0, 0x111111, 1));
  const auto rows = rig.rows();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].frame.serial, 0x111111u);
  EXPECT_EQ(rig.client->counts()[0].foreign, 1u);
}

TEST(ClientLoop, GivenTheSameDatagramTwiceAndAGap_ThenItIsWrittenOnceAndTheGapCountsAsLoss) {
  Rig rig;
  const auto d = datagram(5, 10, 0x333333, 1);
  send_from("127.0.0.1", rig.port, d);
  send_from("127.0.0.1", rig.port, d);
  send_from("127.0.0.1", rig.port, datagram(5, 13, 0x333333, 2));
  const auto rows = rig.rows();
  EXPECT_EQ(rows.size(), 2u);
  EXPECT_EQ(rig.client->counts()[0].duplicates, 1u);
  EXPECT_EQ(rig.client->counts()[0].lost, 2u);
}

TEST(ClientLoop, GivenMalformedDatagramsAndABadFrameChecksum_ThenNothingIsRecorded) {
  Rig rig;
  send_from("127.0.0.1", rig.port, {0x42, 0x53, 9, 1});
  auto bad = datagram(1, 0, 0x444444, 1);
  bad.back() ^= 0x01;  // frame checksum
  send_from("127.0.0.1", rig.port, bad);
  EXPECT_TRUE(rig.rows().empty());
  EXPECT_EQ(rig.client->counts()[0].malformed, 2u);
}

TEST(ClientLoop, GivenQuitOnTheInput_ThenQuitIsRequested) {
  Rig rig;
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  rig.client->set_input_fd(p[0]);
  ASSERT_EQ(::write(p[1], "status\nquit\n", 12), 12);
  rig.client->run_once(50);
  EXPECT_TRUE(rig.client->quit_requested());
  ::close(p[0]);
  ::close(p[1]);
}

TEST(ClientLoop, GivenAMinimumTurnWhenDatagramsArriveThenTheTurnSleepsItsRestAndTakesTheNextOnesInOneBatch) {
  Rig rig(40'000);
  send_from("127.0.0.1", rig.port, datagram(1, 0, 0xABCDEF, 1'700'000'000'000'000));
  const auto t0 = std::chrono::steady_clock::now();
  rig.client->run_once(100);
  const auto turn = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(turn, std::chrono::milliseconds(40));  // a lower bound: the sleep guarantees it
  // Datagrams that arrive meanwhile wait in the socket and come in the next
  // turn together, with their own kernel receive times.
  send_from("127.0.0.1", rig.port, datagram(1, 1, 0xABCDEF, 1'700'000'000'001'000));
  send_from("127.0.0.1", rig.port, datagram(1, 2, 0xABCDEF, 1'700'000'000'002'000));
  const auto rows = rig.rows();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2].send_time_us, 1'700'000'000'002'000);
  EXPECT_LE(rows[1].recv_time_us, rows[2].recv_time_us);
}
