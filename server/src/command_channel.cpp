#include "boomsense/server/command_channel.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/net.hpp"

namespace boomsense::server {

using daemon::LogLevel;

CommandChannel::CommandChannel(int listen_fd, size_t max_connections, Handler handler, int64_t idle_timeout_us)
    : listen_fd_(listen_fd),
      max_connections_(max_connections),
      handler_(std::move(handler)),
      idle_timeout_us_(idle_timeout_us) {}

CommandChannel::~CommandChannel() {
  for (auto& c : connections_) ::close(c.fd);
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

void CommandChannel::add_poll_fds(std::vector<pollfd>& fds) const {
  fds.push_back({listen_fd_, POLLIN, 0});
  for (const auto& c : connections_) {
    short events = c.closing ? short{0} : short{POLLIN};
    if (!c.out.empty()) events = static_cast<short>(events | POLLOUT);
    fds.push_back({c.fd, events, 0});
  }
}

void CommandChannel::service(const std::vector<pollfd>& fds, size_t first, int64_t now_us) {
  now_us_ = now_us;
  // Connections first (their indices match the poll vector), then accept.
  const size_t n = connections_.size();
  std::vector<bool> keep(n, true);
  for (size_t i = 0; i < n && first + 1 + i < fds.size(); ++i) {
    const short revents = fds[first + 1 + i].revents;
    Connection& c = connections_[i];
    if (revents & (POLLIN | POLLHUP | POLLERR)) keep[i] = read_from(c);
    if (keep[i] && !c.out.empty()) keep[i] = write_to(c);
    if (keep[i] && c.closing && c.out.empty()) keep[i] = false;
    if (keep[i] && !c.closing && now_us - c.last_heard_us > idle_timeout_us_) {
      ++timed_out_;
      daemon::log(LogLevel::kInfo, "command channel: {} idle for {} s; closing", c.peer, idle_timeout_us_ / 1'000'000);
      static constexpr char kIdle[] = "error: idle too long; closing\n";
      [[maybe_unused]] const ssize_t w = ::send(c.fd, kIdle, sizeof kIdle - 1, MSG_DONTWAIT | MSG_NOSIGNAL);
      keep[i] = false;
    }
  }
  std::vector<Connection> kept;
  kept.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (keep[i]) {
      kept.push_back(std::move(connections_[i]));
    } else {
      daemon::log(LogLevel::kInfo, "command channel: {} closed", connections_[i].peer);
      ::close(connections_[i].fd);
    }
  }
  connections_ = std::move(kept);
  if (first < fds.size() && (fds[first].revents & POLLIN)) accept_all();
}

void CommandChannel::accept_all() {
  for (;;) {
    sockaddr_in peer{};
    socklen_t len = sizeof peer;
    const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      return;  // EAGAIN, or out of descriptors: try again on the next wake-up
    }
    const std::string name = daemon::format_endpoint(peer);
    if (connections_.size() >= max_connections_) {
      // Full: one that never sent a whole line (half-open, or idle since
      // its connect), silent the longest, makes room; only when every one
      // has talked, the longest silent of all. So connections that send
      // nothing cannot lock the channel until their idle timeout, and a
      // client that talks (the cabin's pings) keeps its place in a flood.
      Connection* victim = nullptr;
      const auto before = [](const Connection& a, const Connection& b) {
        if (a.talked != b.talked) return !a.talked;
        return a.last_heard_us < b.last_heard_us;
      };
      for (auto& c : connections_) {
        if (!c.closing && (victim == nullptr || before(c, *victim))) victim = &c;
      }
      if (victim == nullptr) {  // every slot is finishing its replies
        ++refused_;
        static constexpr char kFull[] = "error: too many connections\n";
        [[maybe_unused]] const ssize_t w = ::send(fd, kFull, sizeof kFull - 1, MSG_DONTWAIT | MSG_NOSIGNAL);
        ::close(fd);
        daemon::log(LogLevel::kWarning, "command channel: refused {} (limit of {} connections)", name,
                    max_connections_);
        continue;
      }
      ++evicted_;
      if (evicted_ == 1 || evicted_ % 100 == 0)  // a flood logs one line per hundred, not one per connection
        daemon::log(LogLevel::kWarning,
                    "command channel: limit of {} connections reached; closing the longest silent ({}), "
                    "{} so far",
                    max_connections_, victim->peer, evicted_);
      static constexpr char kEvicted[] = "error: too many connections; closing the longest silent\n";
      [[maybe_unused]] const ssize_t w =
          ::send(victim->fd, kEvicted, sizeof kEvicted - 1, MSG_DONTWAIT | MSG_NOSIGNAL);
      ::close(victim->fd);
      *victim = std::move(connections_.back());
      connections_.pop_back();
    }
    ++accepted_;
    daemon::log(LogLevel::kInfo, "command channel: {} connected", name);
    connections_.push_back(Connection{fd, name, {}, {}, false, now_us_, false});
  }
}

bool CommandChannel::read_from(Connection& c) {
  char buffer[4096];
  // A bounded number of reads per wake-up: a peer streaming junk must not
  // keep the loop from the serial line (poll is level-triggered, the rest
  // is read on the next turn).
  for (int round = 0; round < 4; ++round) {
    const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, MSG_DONTWAIT);
    if (n == 0) {  // peer closed: finish the replies, then close
      c.closing = true;
      return !c.out.empty();
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    if (c.closing) continue;  // discard input after a fatal line
    c.last_heard_us = now_us_;
    const auto result = c.in.append(std::string_view(buffer, static_cast<size_t>(n)), [&](std::string_view line) {
      ++lines_;
      c.talked = true;
      daemon::log(LogLevel::kInfo, "command from {}: {}", c.peer, daemon::escape_for_log(line));
      std::string reply = handler_(line);
      if (!reply.empty()) {
        c.out += reply;
        c.out += '\n';
      }
    });
    if (result == CommandLineBuffer::Result::kOverlong) {
      daemon::log(LogLevel::kWarning, "command channel: {} sent a line over {} bytes; closing", c.peer, kMaxLineBytes);
      c.out += "error: line longer than 4096 bytes; closing\n";
      c.closing = true;
    }
    if (c.out.size() > kMaxPendingReplyBytes) {
      daemon::log(LogLevel::kWarning, "command channel: {} does not read its replies; closing", c.peer);
      return false;
    }
  }
  return true;
}

bool CommandChannel::write_to(Connection& c) {
  while (!c.out.empty()) {
    const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    c.out.erase(0, static_cast<size_t>(n));
  }
  return true;
}

}  // namespace boomsense::server
