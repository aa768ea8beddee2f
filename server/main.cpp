// boomsense-server CLIENT_IP PORT SERIAL_DEVICE BAUD [PACKET_SIZE]
// (../shared/INTERFACES.md section 5; docs/acquisition.md). The daemon edge:
// command line, config file, signals, the real clock.
#include <sys/random.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>

#include "boomsense/cli/numeric.hpp"
#include "boomsense/cli/parse_error.hpp"
#include "boomsense/cli/stop_signals.hpp"
#include "boomsense/daemon/clock.hpp"
#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/net.hpp"
#include "boomsense/daemon/notify.hpp"
#include "boomsense/protocol/files.hpp"
#include "boomsense/server/config.hpp"
#include "boomsense/server/server.hpp"

namespace {


struct Options {
  std::string client_ip;
  std::string port;
  std::string device;
  std::string baud;
  std::string packet_size;
  std::string config;
  std::string command_address = "0.0.0.0";
  double reopen_interval_s = 0.5;
  size_t max_connections = 32;
  double idle_timeout_s = 60.0;
};

// Fills what the command line left unset from the TOML file
// (server/config.hpp: every key checked, FILE:LINE on anything else).
struct GivenOnCommandLine {
  bool command_address = false, reopen_interval_s = false, max_connections = false, idle_timeout_s = false;
};
void apply_config(Options& o, const std::string& path, const GivenOnCommandLine& given) {
  const boomsense::server::ServerConfigFile c =
      boomsense::server::parse_server_config(boomsense::protocol::read_text_file(path), path);
  const auto text = [](const std::optional<std::string>& value, std::string& field) {
    if (field.empty() && value) field = *value;
  };
  text(c.client_ip, o.client_ip);
  text(c.port, o.port);
  text(c.device, o.device);
  text(c.baud, o.baud);
  text(c.packet_size, o.packet_size);
  if (c.command_address && !given.command_address) o.command_address = *c.command_address;
  if (c.reopen_interval_s && !given.reopen_interval_s) o.reopen_interval_s = *c.reopen_interval_s;
  if (c.max_connections && !given.max_connections) o.max_connections = *c.max_connections;
  if (c.idle_timeout_s && !given.idle_timeout_s) o.idle_timeout_s = *c.idle_timeout_s;
}

uint32_t random_session_id() {
  uint32_t id = 0;
  if (getrandom(&id, sizeof id, 0) != static_cast<ssize_t>(sizeof id)) {
    id = static_cast<uint32_t>(boomsense::daemon::SystemClock().realtime_us()) ^ static_cast<uint32_t>(getpid());
  }
  return id;
}

int run(const Options& o) {
  using namespace boomsense;
  if (o.client_ip.empty() || o.port.empty() || o.device.empty() || o.baud.empty())
    throw std::runtime_error(
        "CLIENT_IP, PORT, SERIAL_DEVICE and BAUD are required (on the command line or in --config)");
  const auto client = daemon::parse_ipv4(o.client_ip);
  if (!client) throw std::runtime_error(fmt::format("CLIENT_IP '{}' is not a dot-decimal IPv4 address", o.client_ip));
  const auto port = daemon::parse_port(o.port);
  if (!port || *port == 65535) throw std::runtime_error(fmt::format("PORT '{}' is not a port in 1..65534", o.port));
  unsigned long baud = 0;
  try {
    size_t used = 0;
    baud = std::stoul(o.baud, &used);
    if (used != o.baud.size()) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw std::runtime_error(fmt::format("BAUD '{}' is not a number", o.baud));
  }
  const auto speed = server::baud_to_speed(static_cast<uint32_t>(baud));
  if (!speed || baud > 4'000'000) throw std::runtime_error(fmt::format("BAUD {} is not a standard rate", o.baud));
  server::ServerSettings settings;
  if (!o.packet_size.empty()) {
    try {
      size_t used = 0;
      settings.packet_size = std::stoul(o.packet_size, &used);
      if (used != o.packet_size.size()) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw std::runtime_error(fmt::format("PACKET_SIZE '{}' is not a number", o.packet_size));
    }
    if (protocol::records_per_datagram(settings.packet_size) == 0 || settings.packet_size > 65507)
      throw std::runtime_error(fmt::format("PACKET_SIZE {} is outside {}..65507 bytes", settings.packet_size,
                                           protocol::kSingleFrameDatagramSize));
  }
  if (!(o.reopen_interval_s > 0.0 && o.reopen_interval_s <= 0.5))
    throw std::runtime_error("--reopen-interval-s must be in (0, 0.5]");
  if (o.max_connections < 1 || o.max_connections > 1024) throw std::runtime_error("--max-connections must be 1..1024");
  settings.reopen_interval_us = static_cast<int64_t>(o.reopen_interval_s * 1e6);
  settings.max_connections = o.max_connections;
  if (!(o.idle_timeout_s >= 0.1 && o.idle_timeout_s <= 86400.0))
    throw std::runtime_error("--idle-timeout-s must be in 0.1..86400");
  settings.idle_timeout_us = static_cast<int64_t>(o.idle_timeout_s * 1e6);
  settings.session_id = random_session_id();
  const auto command_address = daemon::parse_ipv4(o.command_address);
  if (!command_address)
    throw std::runtime_error(fmt::format("--command-address '{}' is not an IPv4 address", o.command_address));

  server::TermiosSerialLine line(o.device, *speed);
  if (const std::string error = line.open(); !error.empty())
    throw std::runtime_error(fmt::format("{}: {}", o.device, error));
  server::UdpSink sink(daemon::make_endpoint(*client, *port));
  const int listen_fd = daemon::listen_tcp(*command_address, static_cast<uint16_t>(*port + 1), 64);

  daemon::SystemClock clock;
  server::Server srv(settings, line, sink, listen_fd, clock);
  daemon::log(daemon::LogLevel::kNotice,
              "forwarding {} ({} baud) to {}:{}, {} frame(s) per datagram, session {:08x}; command channel on TCP {}",
              o.device, baud, o.client_ip, *port, protocol::records_per_datagram(settings.packet_size),
              settings.session_id, *port + 1);
  // systemd (Type=notify): ready once the device and the sockets are open;
  // a status line every second; watchdog pings from this loop only, so a
  // stuck loop is restarted (nothing without NOTIFY_SOCKET).
  daemon::Notifier notifier;
  const auto status_line = [&](const server::ServerStatus& st, uint64_t frames_per_s) {
    return fmt::format("{} {}: {} frames/s to {}:{}, {} command connection(s), {} reopen(s)", o.device,
                       st.device_open ? "open" : "lost", frames_per_s, o.client_ip, *port, st.connections,
                       st.reconnects);
  };
  notifier.ready(status_line(srv.status(), 0));
  int64_t next_status_us = clock.monotonic_us() + 1'000'000;
  uint64_t frames_at_status = 0;
  while (!boomsense::cli::stop_requested()) {
    srv.run_once(200);
    const int64_t now_us = clock.monotonic_us();
    notifier.watchdog(now_us);
    if (notifier.enabled() && now_us >= next_status_us) {
      const auto st = srv.status();
      notifier.status(status_line(st, st.decoder.frames_accepted - frames_at_status));
      frames_at_status = st.decoder.frames_accepted;
      next_status_us = now_us + 1'000'000;
    }
  }
  notifier.stopping("stopping");
  const auto s = srv.status();
  daemon::log(daemon::LogLevel::kNotice,
              "stopping: frames_accepted={} checksum_failures={} bytes_skipped={} reconnects={} frames_dropped={}",
              s.decoder.frames_accepted, s.decoder.checksum_failures, s.decoder.bytes_skipped, s.reconnects,
              s.forwarder.frames_dropped);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  boomsense::daemon::set_log_program("boomsense-server");
  CLI::App app{
      "boomsense-server: read IMU frames from a serial device, stamp them (UTC) and send them by UDP to\n"
      "CLIENT_IP:PORT; command channel (ping, status, metrics) on TCP PORT+1.\n"
      "Example: boomsense-server 192.168.1.2 50000 /dev/ttyACM0 115200"};
  Options o;
  app.add_option("CLIENT_IP", o.client_ip, "client address (dot-decimal IPv4)");
  app.add_option("PORT", o.port, "client UDP port; the command channel listens on PORT+1");
  app.add_option("SERIAL_DEVICE", o.device, "serial device, e.g. /dev/ttyACM0");
  app.add_option("BAUD", o.baud, "baud rate (a standard rate; ignored by the Teensy's USB serial)");
  app.add_option("PACKET_SIZE", o.packet_size, "largest datagram in bytes (default: one frame, 44)");
  app.add_option("--client-ip", o.client_ip, "same as CLIENT_IP");
  app.add_option("--port", o.port, "same as PORT");
  app.add_option("--device", o.device, "same as SERIAL_DEVICE");
  app.add_option("--baud", o.baud, "same as BAUD");
  app.add_option("--packet-size", o.packet_size, "same as PACKET_SIZE");
  app.add_option("--config", o.config, "TOML file with any of the keys above (command line wins)");
  auto* command_address =
      app.add_option("--command-address", o.command_address, "address the command channel listens on")
          ->capture_default_str();
  auto* reopen = app.add_option("--reopen-interval-s", o.reopen_interval_s, "retry period for a lost device (<= 0.5)")
                     ->capture_default_str()
                     ->check(boomsense::cli::in_range(0.001, 0.5));
  auto* max_connections = app.add_option("--max-connections", o.max_connections, "command-channel connections at once")
                              ->capture_default_str()
                              ->check(boomsense::cli::in_range(1, 1024));
  auto* idle = app.add_option("--idle-timeout-s", o.idle_timeout_s, "close a command connection silent this long")
                   ->capture_default_str()
                   ->check(boomsense::cli::in_range(0.1, 86400.0));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return boomsense::cli::exit_for(app, e, "boomsense-server");
  }
  boomsense::cli::install_stop_signals(boomsense::cli::OnStopSignal::kInterrupt);
  try {
    if (!o.config.empty())
      apply_config(o, o.config,
                   {command_address->count() > 0, reopen->count() > 0, max_connections->count() > 0,
                    idle->count() > 0});
    return run(o);
  } catch (const std::exception& e) {
    boomsense::daemon::log(boomsense::daemon::LogLevel::kError, "{}", e.what());
    return 1;
  }
}
