// Command channel over real TCP on loopback.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

#include "boomsense/daemon/net.hpp"
#include "boomsense/server/command_channel.hpp"

namespace bs = boomsense::server;

namespace {

uint16_t bound_port(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

int connect_to(uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in to = boomsense::daemon::make_endpoint(*boomsense::daemon::parse_ipv4("127.0.0.1"), port);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof to) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

struct Fixture {
  Fixture(size_t max_connections = 16)
      : listen_fd(boomsense::daemon::listen_tcp(*boomsense::daemon::parse_ipv4("127.0.0.1"), 0, 64)),
        port(bound_port(listen_fd)),
        channel(listen_fd, max_connections, [this](std::string_view line) {
          seen.emplace_back(line);
          return line == "ping" ? std::string("pong") : "error: unknown command '" + std::string(line) + "'";
        }) {}

  void pump(int turns = 20) {
    for (int i = 0; i < turns; ++i) {
      std::vector<pollfd> fds;
      channel.add_poll_fds(fds);
      ::poll(fds.data(), fds.size(), 5);
      channel.service(fds, 0, now_us);
    }
  }

  // Reads what arrived on `fd` while pumping the channel.
  std::string read_reply(int fd) {
    std::string out;
    for (int i = 0; i < 100 && out.find('\n') == std::string::npos; ++i) {
      pump(1);
      char buf[8192];
      const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
      if (n > 0) out.append(buf, static_cast<size_t>(n));
      if (n == 0) break;
    }
    return out;
  }

  int64_t now_us = 0;  // the channel's clock, driven by the test
  int listen_fd;
  uint16_t port;
  std::vector<std::string> seen;
  bs::CommandChannel channel;
};

void send_all(int fd, const std::string& s) {
  ASSERT_EQ(::send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size()));
}

}  // namespace

TEST(CommandChannel, GivenAConnection_WhenPingIsSent_ThenPongComesBack) {
  Fixture f;
  const int c = connect_to(f.port);
  ASSERT_GE(c, 0);
  send_all(c, "ping\n");
  EXPECT_EQ(f.read_reply(c), "pong\n");
  ::close(c);
}

TEST(CommandChannel, GivenCrLfLines_WhenTwoArriveInOneSegment_ThenBothAreHandledWithoutTheCr) {
  Fixture f;
  const int c = connect_to(f.port);
  send_all(c, "ping\r\nhello\r\n");
  f.pump(20);
  ASSERT_EQ(f.seen.size(), 2u);
  EXPECT_EQ(f.seen[0], "ping");
  EXPECT_EQ(f.seen[1], "hello");
  ::close(c);
}

TEST(CommandChannel, GivenALineOver4KiB_WhenItArrives_ThenThatConnectionGetsAnErrorAndIsClosed) {
  Fixture f;
  const int c = connect_to(f.port);
  const int other = connect_to(f.port);
  send_all(c, std::string(5000, 'x'));
  std::string got;
  for (int i = 0; i < 100; ++i) {
    f.pump(1);
    char buf[8192];
    const ssize_t n = ::recv(c, buf, sizeof buf, MSG_DONTWAIT);
    if (n > 0) got.append(buf, static_cast<size_t>(n));
    if (n == 0) break;  // closed by the server
  }
  EXPECT_NE(got.find("error: line longer than 4096 bytes"), std::string::npos);
  EXPECT_TRUE(f.seen.empty());
  // The other connection is untouched.
  send_all(other, "ping\n");
  EXPECT_EQ(f.read_reply(other), "pong\n");
  ::close(c);
  ::close(other);
}

TEST(CommandChannel, GivenALineOfExactly4KiB_WhenItArrives_ThenItIsHandled) {
  Fixture f;
  const int c = connect_to(f.port);
  send_all(c, std::string(4096, 'y') + "\n");
  const std::string reply = f.read_reply(c);
  EXPECT_EQ(f.seen.size(), 1u);
  EXPECT_EQ(reply.rfind("error: unknown command", 0), 0u);
  ::close(c);
}

TEST(CommandChannel, GivenTheLimitOf16_WhenA17thConnects_ThenTheLongestSilentMakesRoomAndTheOthersStillWork) {
  Fixture f(16);
  std::vector<int> clients;
  for (int i = 0; i < 16; ++i) {
    clients.push_back(connect_to(f.port));
    f.pump(2);
  }
  EXPECT_EQ(f.channel.connection_count(), 16u);
  // Clients 1..15 talk; client 0 only connected (half-open, as a flood's).
  f.now_us += 1'000'000;
  for (int i = 1; i < 16; ++i) {
    send_all(clients[static_cast<size_t>(i)], "ping\n");
    EXPECT_EQ(f.read_reply(clients[static_cast<size_t>(i)]), "pong\n");
  }
  const int extra = connect_to(f.port);
  f.pump(5);
  char buf[256] = {};
  std::string closed;
  for (int i = 0; i < 50; ++i) {
    const ssize_t n = ::recv(clients[0], buf, sizeof buf, MSG_DONTWAIT);
    if (n > 0) closed.append(buf, static_cast<size_t>(n));
    if (n == 0) break;
    f.pump(1);
  }
  EXPECT_EQ(closed, "error: too many connections; closing the longest silent\n");
  EXPECT_EQ(f.channel.connection_count(), 16u);
  EXPECT_EQ(f.channel.connections_evicted(), 1u);
  send_all(extra, "ping\n");
  EXPECT_EQ(f.read_reply(extra), "pong\n");
  for (int i = 1; i < 16; ++i) {
    send_all(clients[static_cast<size_t>(i)], "ping\n");
    EXPECT_EQ(f.read_reply(clients[static_cast<size_t>(i)]), "pong\n");
  }
  for (int c : clients) ::close(c);
  ::close(extra);
}

TEST(CommandChannel, GivenBinaryJunkWithNewlines_WhenItArrives_ThenEachLineIsAnsweredAndNothingBreaks) {
  Fixture f;
  const int c = connect_to(f.port);
  std::string junk;
  for (int i = 0; i < 256; ++i) junk.push_back(static_cast<char>(i));
  send_all(c, junk + "\nping\n");
  f.pump(20);
  ASSERT_GE(f.seen.size(), 2u);
  EXPECT_EQ(f.seen.back(), "ping");
  ::close(c);
}

TEST(CommandChannel, GivenAConnectionSilentPastTheIdleTimeout_ThenItIsClosedAndAnActiveOneIsKept) {
  Fixture f;  // 60 s idle timeout, on the test's clock
  const int idle = connect_to(f.port);
  const int active = connect_to(f.port);
  ASSERT_GE(idle, 0);
  ASSERT_GE(active, 0);
  f.pump(5);
  ASSERT_EQ(f.channel.connection_count(), 2u);
  f.now_us = 50'000'000;
  send_all(active, "ping\n");
  EXPECT_EQ(f.read_reply(active), "pong\n");
  f.now_us = 61'000'000;  // the idle one has been silent for 61 s, the active one for 11 s
  f.pump(3);
  EXPECT_EQ(f.channel.connection_count(), 1u);
  EXPECT_EQ(f.channel.connections_timed_out(), 1u);
  std::string got;
  char buf[256];
  for (ssize_t n; (n = ::recv(idle, buf, sizeof buf, 0)) > 0;) got.append(buf, static_cast<size_t>(n));
  EXPECT_EQ(got, "error: idle too long; closing\n");
  send_all(active, "ping\n");
  EXPECT_EQ(f.read_reply(active), "pong\n");
  ::close(idle);
  ::close(active);
}
