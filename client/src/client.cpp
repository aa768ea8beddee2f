#include "boomsense/client/client.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/net.hpp"
#include "boomsense/protocol/datagram.hpp"

namespace boomsense::client {

using daemon::LogLevel;

namespace {
constexpr size_t kMaxInputLineBytes = 4096;
}

Client::Client(const ClientSettings& settings, RecordingOutput& output, std::function<void(std::string_view)> messages,
               const daemon::Clock& clock)
    : settings_(settings),
      output_(output),
      messages_(std::move(messages)),
      clock_(clock),
      ingest_(settings.servers.size()),
      warned_malformed_(settings.servers.size(), false),
      commands_(
          settings.servers, {settings.reconnect_interval_us, settings.ping_interval_us, settings.path_window_s}, clock,
          [this](size_t server, std::string_view line) {
            const ServerEndpoint& s = settings_.servers[server];
            messages_(fmt::format("server {}:{}: {}", s.ip, s.port + 1, daemon::escape_for_log(line)));
          },
          [this](size_t server, double one_way_s) { on_path_delay(server, one_way_s); }),
      board_(settings.servers.size(), settings.units),
      path_us_(settings.servers.size()),
      serials_(settings.servers.size()) {
  for (const auto& server : settings_.servers) {
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) throw std::runtime_error(fmt::format("UDP socket: {}", std::strerror(errno)));
    udp_fds_.push_back(fd);
    const int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one);
    // Room for bursts while the loop writes the recording (1 MiB asked; the
    // kernel caps it at net.core.rmem_max).
    const int rcvbuf = 1 << 20;
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    const sockaddr_in local = daemon::make_endpoint(settings_.bind_address, server.port);
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0)
      throw std::runtime_error(
          fmt::format("UDP port {} (server {}): {}", server.port, server.ip, std::strerror(errno)));
  }
  next_status_us_ = clock_.monotonic_us() + settings_.status_interval_us;
}

Client::~Client() {
  for (int fd : udp_fds_) ::close(fd);
}

void Client::run_once(int timeout_ms) {
  const int64_t now_us = clock_.monotonic_us();
  if (settings_.command_channels) commands_.connect_due();
  fds_.clear();
  for (int fd : udp_fds_) fds_.push_back({fd, POLLIN, 0});
  const size_t links_index = fds_.size();
  commands_.add_poll_fds(fds_);
  const size_t input_index = fds_.size();
  fds_.push_back({input_fd_, POLLIN, 0});
  fds_.push_back({wake_fd_, POLLIN, 0});
  if (settings_.status_interval_us > 0) {
    const int64_t until_status_ms = (next_status_us_ - now_us + 999) / 1000;
    if (until_status_ms < timeout_ms) timeout_ms = until_status_ms < 0 ? 0 : static_cast<int>(until_status_ms);
  }
  const int ready = ::poll(fds_.data(), fds_.size(), timeout_ms);
  bool received = false;
  if (ready > 0) {
    for (size_t i = 0; i < udp_fds_.size(); ++i) {
      if (fds_[i].revents & POLLIN) {
        receive(i, 256);
        received = true;
      }
    }
    commands_.service(fds_, links_index);
    if (fds_[input_index].revents) read_input();
    if (fds_[input_index + 1].revents & POLLIN) {
      char sink[64];
      [[maybe_unused]] const ssize_t r = ::read(wake_fd_, sink, sizeof sink);
    }
  }
  if (received && settings_.min_turn_us > 0 && !commands_.awaiting_own_ping()) {
    // Pace the wake-ups (see ClientSettings::min_turn_us); the wake pipe and
    // the input are served after at most this sleep. Not while a ping of ours
    // is out: its pong would be read late and the path delay overstated.
    const int64_t rest_us = settings_.min_turn_us - (clock_.monotonic_us() - now_us);
    if (rest_us > 0) {
      timespec ts{static_cast<time_t>(rest_us / 1'000'000), static_cast<long>(rest_us % 1'000'000) * 1000};
      while (::nanosleep(&ts, &ts) != 0 && errno == EINTR) {}
    }
  }
  const int64_t after_us = clock_.monotonic_us();
  output_.flush_if_due(after_us);
  if (settings_.status_interval_us > 0 && after_us >= next_status_us_) {
    std::string line = board_.line(after_us, counts());
    // After a write error the frames still arrive (and feed the live view)
    // but are not in the file: the status says how many, every second.
    if (output_.failed())
      line += fmt::format(" | not recorded {} (write failed)", output_.rows() - output_.rows_written());
    messages_(line);
    // Next second boundary after now: a slow turn does not make lines bunch up.
    while (next_status_us_ <= after_us) next_status_us_ += settings_.status_interval_us;
  }
}

void Client::receive(size_t server_index, int budget) {
  const int fd = udp_fds_[server_index];
  uint8_t buffer[65536];
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval))];
  for (int i = 0; i < budget; ++i) {
    sockaddr_in from{};
    iovec iov{buffer, sizeof buffer};
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;  // EAGAIN: nothing more queued
    }
    int64_t recv_us = -1;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        recv_us = static_cast<int64_t>(tv.tv_sec) * 1'000'000 + tv.tv_usec;
      }
    }
    if (recv_us < 0) recv_us = clock_.realtime_us();
    // Only the configured server's address is accepted (INTERFACES 5).
    if (from.sin_addr.s_addr != settings_.servers[server_index].address.s_addr) {
      ingest_.count_foreign(server_index);
      if (ingest_.stats()[server_index].counts.foreign == 1)
        daemon::log(LogLevel::kWarning, "port {}: dropping datagrams from {} (expected {})",
                    settings_.servers[server_index].port, daemon::format_endpoint(from),
                    settings_.servers[server_index].ip);
      continue;
    }
    handle_datagram(server_index, buffer, static_cast<size_t>(n), recv_us);
  }
}

void Client::handle_datagram(size_t server_index, const uint8_t* data, size_t size, int64_t recv_us) {
  const int64_t mono_us = clock_.monotonic_us();
  const protocol::DatagramError error =
      ingest_.accept(server_index, data, size, recv_us, [&](const protocol::RecordingRow& row) {
        auto& seen = serials_[server_index];
        if (std::find(seen.begin(), seen.end(), row.frame.serial) == seen.end()) {
          seen.push_back(row.frame.serial);  // a new unit on this path: its `# path` line first
          if (path_us_[server_index]) write_path(row.frame.serial, *path_us_[server_index]);
        }
        output_.append(row);
        board_.record(server_index, row.frame.serial, row.frame.temp_raw, mono_us);
        if (row_sink_) row_sink_(server_index, row);
      });
  if (error != protocol::DatagramError::kOk && !warned_malformed_[server_index]) {
    warned_malformed_[server_index] = true;
    daemon::log(LogLevel::kWarning, "server {}:{}: bad datagram ({})", settings_.servers[server_index].ip,
                settings_.servers[server_index].port, protocol::to_string(error));
  }
}

void Client::send_command(std::string_view line) { commands_.send_to_all(line); }

std::vector<ServerMetrics> Client::server_metrics() const {
  std::vector<ServerMetrics> out;
  const auto counts = ingest_.counts();
  for (size_t i = 0; i < settings_.servers.size(); ++i) {
    ServerMetrics m;
    m.server = fmt::format("{}:{}", settings_.servers[i].ip, settings_.servers[i].port);
    for (const uint32_t serial : serials_[i]) {  // units by the [units] table, else unit i+1 = server i
      int unit = settings_.units.empty() ? static_cast<int>(i) + 1 : 0;
      for (const auto& u : settings_.units)
        if (u.serial == serial) unit = u.unit;
      if (unit == 0) continue;
      if (!m.units.empty()) m.units += ',';
      m.units += std::to_string(unit);
    }
    m.datagrams = ingest_.stats()[i].datagrams;
    m.frames_recorded = ingest_.stats()[i].frames_recorded;
    m.counts = counts[i];
    if (path_us_[i]) m.path_delay_s = static_cast<double>(*path_us_[i]) * 1e-6;
    m.command_connected = commands_.connected(i);
    out.push_back(std::move(m));
  }
  return out;
}

void Client::on_path_delay(size_t server, double one_way_s) {
  const int64_t us = static_cast<int64_t>(std::llround(one_way_s * 1e6)) + settings_.usb_delay_us;
  auto& last = path_us_[server];
  if (last && std::llabs(us - *last) < settings_.path_change_us) return;
  last = us;
  for (uint32_t serial : serials_[server]) write_path(serial, us);
}

void Client::write_path(uint32_t serial, int64_t min_delay_us) {
  const protocol::PathDelayComment c{serial, min_delay_us};
  output_.append_line(protocol::format_path_comment(c));
  if (path_sink_) path_sink_(c);
}

void Client::read_input() {
  char buffer[1024];
  const ssize_t n = ::read(input_fd_, buffer, sizeof buffer);
  if (n <= 0) {
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
    input_fd_ = -1;  // end of input is not `quit`: a daemon may run with </dev/null
    return;
  }
  input_.append(buffer, static_cast<size_t>(n));
  size_t start = 0;
  for (size_t nl; (nl = input_.find('\n', start)) != std::string::npos; start = nl + 1) {
    std::string line = input_.substr(start, nl - start);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line == "quit") {
      quit_ = true;
    } else if (!line.empty()) {
      send_command(line);
    }
  }
  input_.erase(0, start);
  if (input_.size() > kMaxInputLineBytes) input_.clear();
}

void Client::drain_and_flush() {
  for (size_t i = 0; i < udp_fds_.size(); ++i) receive(i, 1 << 20);
  output_.flush();
}

}  // namespace boomsense::client
