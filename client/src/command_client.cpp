#include "boomsense/client/command_client.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/net.hpp"

namespace boomsense::client {

using daemon::LogLevel;

namespace {
constexpr size_t kMaxCommandLineBytes = 4096;
constexpr size_t kMaxQueuedBytes = 64 * 1024;
constexpr std::string_view kBlockEnd = "# EOF";
}  // namespace

CommandClient::CommandClient(const std::vector<ServerEndpoint>& servers, Params params, const daemon::Clock& clock,
                             LineSink on_line, PathDelaySink on_path_delay)
    : servers_(servers),
      params_(params),
      clock_(clock),
      on_line_(std::move(on_line)),
      on_path_delay_(std::move(on_path_delay)),
      links_(servers.size()),
      paths_(servers.size(), timing::PathDelayEstimator(params.path_window_s)) {}

CommandClient::~CommandClient() {
  for (auto& l : links_)
    if (l.fd >= 0) ::close(l.fd);
}

void CommandClient::connect_due() {
  const int64_t now_us = clock_.monotonic_us();
  for (size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].fd < 0 && now_us >= links_[i].retry_at_us) start_connect(i);
    if (params_.ping_interval_us > 0 && connected(i) && now_us >= links_[i].next_ping_us) ping(i, now_us);
  }
}

void CommandClient::ping(size_t i, int64_t now_mono_us) {
  Link& l = links_[i];
  l.next_ping_us = now_mono_us + params_.ping_interval_us;
  // Only on an idle connection: a ping queued behind other requests or
  // unsent bytes would time the queue, not the path. A request unanswered
  // for 10 s is given up.
  if (!l.requests.empty() && l.requests.front().sent_us < clock_.realtime_us() - 10'000'000) l.requests.clear();
  if (!l.requests.empty() || !l.out.empty() || l.in_block) return;
  static constexpr char kPing[] = "ping\n";
  const int64_t sent_us = clock_.realtime_us();
  if (::send(l.fd, kPing, sizeof kPing - 1, MSG_DONTWAIT | MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof kPing - 1))
    return;  // full or failing: the next read or ping finds out
  l.requests.push_back({true, sent_us});
}

void CommandClient::reply(size_t i, std::string_view line) {
  Link& l = links_[i];
  if (l.in_block) {  // the rest of a multi-line reply answers no new request
    if (line == kBlockEnd) l.in_block = false;
    on_line_(i, line);
    return;
  }
  if (l.requests.empty()) {  // unsolicited (e.g. "error: too many connections")
    on_line_(i, line);
    return;
  }
  const Request r = l.requests.front();
  l.requests.pop_front();
  if (!r.own_ping) {
    l.in_block = line.starts_with('#') && line != kBlockEnd;
    on_line_(i, line);
    return;
  }
  if (line != "pong") {  // out of step with the server: show it, start over
    l.requests.clear();
    on_line_(i, line);
    return;
  }
  ++l.pongs;
  const auto before = paths_[i].one_way_min_delay_s();
  if (paths_[i].push(r.sent_us, clock_.realtime_us())) {
    const auto after = paths_[i].one_way_min_delay_s();
    if (on_path_delay_ && after && (!before || *after != *before)) on_path_delay_(i, *after);
  }
}

void CommandClient::add_poll_fds(std::vector<pollfd>& fds) const {
  for (const auto& l : links_) {
    short events = 0;
    if (l.fd >= 0) events = l.connected ? static_cast<short>(POLLIN | (l.out.empty() ? 0 : POLLOUT)) : short{POLLOUT};
    fds.push_back({l.fd, events, 0});  // fd -1 is ignored by poll
  }
}

void CommandClient::service(const std::vector<pollfd>& fds, size_t first) {
  for (size_t i = 0; i < links_.size() && first + i < fds.size(); ++i)
    if (fds[first + i].revents) service_link(i, fds[first + i].revents);
}

void CommandClient::start_connect(size_t i) {
  Link& l = links_[i];
  const ServerEndpoint& s = servers_[i];
  l.fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (l.fd < 0) {
    l.retry_at_us = clock_.monotonic_us() + params_.reconnect_interval_us;
    return;
  }
  l.connected = false;
  l.in.clear();
  l.requests.clear();
  l.in_block = false;
  l.next_ping_us = 0;  // the first ping as soon as it is connected
  const sockaddr_in to = daemon::make_endpoint(s.address, static_cast<uint16_t>(s.port + 1));
  if (::connect(l.fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 0) {
    l.connected = true;
  } else if (errno != EINPROGRESS) {
    drop(i, std::strerror(errno));
  }
}

void CommandClient::drop(size_t i, const std::string& why) {
  Link& l = links_[i];
  const ServerEndpoint& s = servers_[i];
  if (l.fd >= 0) ::close(l.fd);
  if (l.connected || !l.warned) {
    daemon::log(LogLevel::kWarning, "command channel {}:{}: {}; retrying every {} s", s.ip, s.port + 1, why,
                static_cast<double>(params_.reconnect_interval_us) * 1e-6);
    l.warned = true;
  }
  l.fd = -1;
  l.connected = false;
  l.out.clear();
  l.requests.clear();
  l.in_block = false;
  l.retry_at_us = clock_.monotonic_us() + params_.reconnect_interval_us;
}

void CommandClient::service_link(size_t i, short revents) {
  Link& l = links_[i];
  const ServerEndpoint& s = servers_[i];
  if (l.fd < 0) return;
  if (!l.connected) {
    int error = 0;
    socklen_t len = sizeof error;
    getsockopt(l.fd, SOL_SOCKET, SO_ERROR, &error, &len);
    if (error != 0 || (revents & (POLLERR | POLLHUP))) {
      drop(i, std::strerror(error != 0 ? error : ECONNREFUSED));
      return;
    }
    l.connected = true;
    l.warned = false;
    daemon::log(LogLevel::kInfo, "command channel {}:{} connected", s.ip, s.port + 1);
    return;
  }
  if (revents & (POLLIN | POLLHUP | POLLERR)) {
    char buffer[4096];
    const ssize_t n = ::recv(l.fd, buffer, sizeof buffer, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
      drop(i, n == 0 ? "closed by the server" : std::strerror(errno));
      return;
    }
    if (n > 0) {
      l.in.append(buffer, static_cast<size_t>(n));
      size_t start = 0;
      for (size_t nl; (nl = l.in.find('\n', start)) != std::string::npos; start = nl + 1)
        reply(i, std::string_view(l.in).substr(start, nl - start));
      l.in.erase(0, start);
      if (l.in.size() > kMaxCommandLineBytes) {
        on_line_(i, l.in);
        l.in.clear();
      }
    }
  }
  if ((revents & POLLOUT) && !l.out.empty()) {
    const ssize_t n = ::send(l.fd, l.out.data(), l.out.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) l.out.erase(0, static_cast<size_t>(n));
  }
}

void CommandClient::send_to_all(std::string_view line) {
  for (auto& l : links_) {
    if (l.fd >= 0 && l.connected && l.out.size() < kMaxQueuedBytes) {
      l.out.append(line);
      l.out += '\n';
      l.requests.push_back({false, 0});
    }
  }
}

bool CommandClient::awaiting_own_ping() const {
  for (const auto& link : links_)
    for (const auto& r : link.requests)
      if (r.own_ping) return true;
  return false;
}

}  // namespace boomsense::client
