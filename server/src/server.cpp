#include "boomsense/server/server.hpp"

#include <cerrno>
#include <cstring>

#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/prometheus.hpp"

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
  ++device_losses_;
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
  s.device_losses = device_losses_;
  s.uptime_us = clock_.monotonic_us() - start_us_;
  s.device_open = line_.is_open();
  s.connections = commands_ ? commands_->connection_count() : 0;
  if (commands_) {
    s.connections_accepted = commands_->connections_accepted();
    s.connections_refused = commands_->connections_refused();
    s.connections_timed_out = commands_->connections_timed_out();
    s.command_lines = commands_->lines_received();
  }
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
  if (line == "metrics") return metrics_text();
  if (line == "help") return "commands: ping, status, metrics, help";
  return fmt::format("error: unknown command '{}' (commands: ping, status, metrics, help)",
                     daemon::escape_for_log(line, 64));
}

std::string Server::metrics_text() const {
  using daemon::PrometheusText;
  using T = PrometheusText::Type;
  const ServerStatus s = status();
  PrometheusText m;
  const auto counter = [&m](const char* name, const char* help, uint64_t value) {
    m.family(name, T::kCounter, help);
    m.sample(name, {}, value);
  };
  const auto gauge = [&m](const char* name, const char* help, double value) {
    m.family(name, T::kGauge, help);
    m.sample(name, {}, value);
  };
  m.family("boomsense_server_info", T::kGauge, "Constant 1; labels name the device and the session id.");
  m.sample("boomsense_server_info",
           {{"device", line_.name()}, {"session", fmt::format("{:08x}", forwarder_.session_id())}}, uint64_t{1});
  gauge("boomsense_server_uptime_seconds", "Seconds since the server started.",
        static_cast<double>(s.uptime_us) * 1e-6);
  gauge("boomsense_server_device_open", "1 while the serial device is open, 0 while it is lost.",
        s.device_open ? 1.0 : 0.0);
  counter("boomsense_server_device_losses_total", "Times the serial device was lost (read error, hangup).",
          s.device_losses);
  counter("boomsense_server_device_reopens_total", "Times a lost serial device was opened again.", s.reconnects);
  counter("boomsense_server_bytes_read_total", "Bytes read from the serial device.", s.forwarder.bytes_fed);
  counter("boomsense_server_frames_read_total", "Frames read from the serial device with a good checksum.",
          s.decoder.frames_accepted);
  counter("boomsense_server_checksum_failures_total",
          "Frame candidates (at a 0x0D byte) whose checksum failed: corruption and resynchronisation.",
          s.decoder.checksum_failures);
  counter("boomsense_server_bytes_skipped_total", "Bytes read that belonged to no accepted frame.",
          s.decoder.bytes_skipped);
  counter("boomsense_server_frames_sent_total", "Frames in datagrams the UDP socket accepted.",
          s.forwarder.frames_sent);
  counter("boomsense_server_frames_dropped_total", "Frames in datagrams the UDP socket refused.",
          s.forwarder.frames_dropped);
  counter("boomsense_server_datagrams_sent_total", "UDP datagrams sent.", s.forwarder.datagrams_sent);
  counter("boomsense_server_send_errors_total", "UDP datagrams the socket refused (buffer full, no route, ...).",
          s.forwarder.datagrams_dropped);
  gauge("boomsense_server_command_connections", "Command-channel connections open now.",
        static_cast<double>(s.connections));
  counter("boomsense_server_command_connections_accepted_total", "Command-channel connections accepted.",
          s.connections_accepted);
  counter("boomsense_server_command_connections_refused_total",
          "Command-channel connections refused (over the connection limit).", s.connections_refused);
  counter("boomsense_server_command_connections_timed_out_total", "Command-channel connections closed as idle.",
          s.connections_timed_out);
  counter("boomsense_server_command_lines_total", "Command-channel lines received.", s.command_lines);
  // The end of a multi-line reply on the line protocol (OpenMetrics' end
  // marker; a comment to a 0.0.4 parser).
  m.comment("EOF");
  std::string text = m.text();
  text.pop_back();  // the channel adds the reply's final newline
  return text;
}

}  // namespace boomsense::server
