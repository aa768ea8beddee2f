#include "boomsense/server/server.hpp"

#include <cerrno>
#include <cstring>

#include "boomsense/daemon/log.hpp"

namespace boomsense::server {

using daemon::LogLevel;

Server::Server(const ServerSettings& settings, SerialLine& line, DatagramSink& sink, int command_listen_fd,
               const daemon::Clock& clock)
    : settings_(settings),
      line_(line),
      forwarder_(sink, settings.session_id, settings.packet_size),
      clock_(clock),
      start_us_(clock.monotonic_us()),
      read_buffer_(16 * 1024) {
  if (command_listen_fd >= 0) {
    commands_ = std::make_unique<CommandChannel>(
        command_listen_fd, settings.max_connections, [this](std::string_view l) { return handle_command(l); },
        settings.idle_timeout_us);
  }
}

void Server::run_once(int timeout_ms) {
  fds_.clear();
  const bool have_line = line_.is_open();
  if (have_line) fds_.push_back({line_.fd(), POLLIN, 0});
  const size_t command_index = fds_.size();
  if (commands_) commands_->add_poll_fds(fds_);
  if (!have_line) {
    const int64_t wait_us = next_reopen_us_ - clock_.monotonic_us();
    const int wait_ms = wait_us <= 0 ? 0 : static_cast<int>((wait_us + 999) / 1000);
    if (wait_ms < timeout_ms) timeout_ms = wait_ms;
  }
  const int ready = ::poll(fds_.data(), fds_.size(), timeout_ms);
  if (ready < 0 && errno != EINTR) daemon::log(LogLevel::kError, "poll: {}", std::strerror(errno));
  if (ready > 0) {
    // The serial line first: forwarding never waits behind the command channel.
    if (have_line && (fds_[0].revents & (POLLIN | POLLHUP | POLLERR | POLLNVAL))) read_line(fds_[0].revents);
  }
  // Also without any event: idle connections expire on time.
  if (commands_) commands_->service(fds_, command_index, clock_.monotonic_us());
  if (!line_.is_open() && clock_.monotonic_us() >= next_reopen_us_) try_reopen();
}

void Server::read_line(short revents) {
  // Drain what is there; a bounded number of reads per turn keeps the
  // command channel served even under a flood.
  for (int round = 0; round < 8 && line_.is_open(); ++round) {
    const ReadResult r = line_.read(read_buffer_.data(), read_buffer_.size());
    if (r.status == ReadResult::Status::kData) {
      // INTERFACES 5: send_* is CLOCK_REALTIME when the frame's last byte was read.
      forwarder_.feed(read_buffer_.data(), r.size, clock_.realtime_us());
      if (r.size < read_buffer_.size()) return;
      continue;
    }
    if (r.status == ReadResult::Status::kLost) {
      lose_device(r.error == 0 ? std::string("hung up") : std::string(std::strerror(r.error)));
    } else if (revents & (POLLHUP | POLLERR | POLLNVAL)) {
      // A driver that flags a hangup but lets read() say "try again" would
      // otherwise make poll() return at once forever (a busy loop).
      lose_device("hangup reported by poll");
    }
    return;
  }
}

void Server::lose_device(const std::string& reason) {
  line_.close();
  forwarder_.reset_decoder();
  daemon::log(LogLevel::kWarning, "device {} lost ({}); retrying every {} ms", line_.name(), reason,
              settings_.reopen_interval_us / 1000);
  next_reopen_us_ = clock_.monotonic_us() + settings_.reopen_interval_us;
  last_open_error_.clear();
}

void Server::try_reopen() {
  const std::string error = line_.open();
  if (error.empty()) {
    ++reconnects_;
    daemon::log(LogLevel::kNotice, "device {} reopened (reconnect {})", line_.name(), reconnects_);
    return;
  }
  // Log a failing reopen once per distinct reason, not every 0.5 s.
  if (error != last_open_error_) {
    daemon::log(LogLevel::kInfo, "device {} not back yet: {}", line_.name(), error);
    last_open_error_ = error;
  }
  next_reopen_us_ = clock_.monotonic_us() + settings_.reopen_interval_us;
}

ServerStatus Server::status() const {
  ServerStatus s;
  s.decoder = forwarder_.decoder_stats();
  s.forwarder = forwarder_.stats();
  s.reconnects = reconnects_;
  s.uptime_us = clock_.monotonic_us() - start_us_;
  s.device_open = line_.is_open();
  s.connections = commands_ ? commands_->connection_count() : 0;
  return s;
}

std::string Server::handle_command(std::string_view line) const {
  while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
  while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
  if (line.empty()) return {};
  if (line == "ping") return "pong";
  if (line == "status") {
    const ServerStatus s = status();
    return fmt::format(
        "status device={} frames_accepted={} checksum_failures={} bytes_skipped={} reconnects={} "
        "uptime_s={:.3f} frames_sent={} frames_dropped={} datagrams_sent={} session={:08x} connections={}",
        s.device_open ? "open" : "lost", s.decoder.frames_accepted, s.decoder.checksum_failures,
        s.decoder.bytes_skipped, s.reconnects, static_cast<double>(s.uptime_us) * 1e-6, s.forwarder.frames_sent,
        s.forwarder.frames_dropped, s.forwarder.datagrams_sent, forwarder_.session_id(), s.connections);
  }
  if (line == "help") return "commands: ping, status, help";
  return fmt::format("error: unknown command '{}' (commands: ping, status, help)", daemon::escape_for_log(line, 64));
}

}  // namespace boomsense::server
