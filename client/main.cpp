// boomsense-client (--server IP PORT | --count N | --servers FILE) [--output NAME]
// (../shared/INTERFACES.md section 5; docs/acquisition.md). The daemon edge:
// command line, signals, the real clock, stdout/stderr.
#include <fcntl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <memory>
#include <optional>
#include <stdexcept>

#include "boomsense/cli/files.hpp"
#include "boomsense/cli/numeric.hpp"
#include "boomsense/cli/parse_error.hpp"
#include "boomsense/cli/stop_signals.hpp"
#include "boomsense/client/client.hpp"
#include "boomsense/crane/config.hpp"
#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/net.hpp"
#include "boomsense/daemon/notify.hpp"
#include "boomsense/daemon/output.hpp"
#include "boomsense/live/live_side.hpp"
#include "boomsense/protocol/files.hpp"

namespace {

// The status line and the command channels' replies, on stdout or stderr:
// never waited for (a reader that stalls, e.g. `| less` left paused, costs
// lines, counted and said once, never the recording).
class MessageLines {
 public:
  explicit MessageLines(int fd) : fd_(fd) {}
  void write(std::string_view text) {
    std::string line(text);
    line += '\n';
    if (boomsense::daemon::write_without_blocking(fd_, line) == boomsense::daemon::WriteResult::kWritten) return;
    if (dropped_++ == 0)
      boomsense::daemon::log(boomsense::daemon::LogLevel::kWarning,
                             "{} is not being read: status lines are dropped until it is (the recording goes on)",
                             fd_ == STDOUT_FILENO ? "stdout" : "stderr");
  }
  uint64_t dropped() const { return dropped_; }

 private:
  int fd_;
  uint64_t dropped_ = 0;
};

struct Options {
  // The servers: --server IP PORT..., --count N (at --address, ports from
  // --base-port) or --servers FILE; the UDP sockets bind to --bind.
  std::vector<std::string> server;
  int count = 0;
  bool count_given = false;
  std::string servers_file;
  std::string address = "127.0.0.1";
  int base_port = 50000;
  std::string bind_address = "0.0.0.0";
  // The recording and what the terminal shows.
  std::string output;
  std::string config;
  double duration_s = 0.0;
  bool no_status = false;
  bool live = false;
  // The command channels (round-trip pings, the delay estimate) and the loop.
  bool no_commands = false;
  double ping_interval_s = 2.0;
  int64_t usb_delay_us = 0;
  double min_turn_ms = 1.0;
  // MQTT: what cannot bind to side.mqtt directly.
  std::string mqtt_url;
  std::string crane_id;
  std::string mqtt_password_file;  // side.mqtt.password is read from it when the command line is parsed
  int mqtt_impact_capacity = 1000;
  std::string sparkplug_group, sparkplug_host;
  // The online estimator's side (--calib and the options that need it): the
  // command line fills it as LiveSide takes it; start() adds what comes from
  // the config and the terminal.
  boomsense::live::LiveOptions side;
};

// The crane id of the MQTT topics: --crane-id, else the config's
// [telemetry] crane_id, else this machine's host name (made topic-safe).
std::string crane_id_for(const Options& o, const boomsense::crane::CraneConfig& crane) {
  if (!o.crane_id.empty()) return o.crane_id;
  if (!crane.crane_id.empty()) return crane.crane_id;
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') return "crane";
  std::string id(host);
  for (char& c : id)
    if (!boomsense::crane::crane_id_problem(std::string(1, c)).empty()) c = '-';
  return id.substr(0, 64);
}

std::string read_secret_file(const std::string& path) {
  std::string text = boomsense::protocol::read_text_file(path);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (text.find('\n') != std::string::npos) throw std::runtime_error(path + ": holds more than one line");
  if (text.empty()) throw std::runtime_error(path + ": is empty (the password is its one line)");
  return text;
}

int run(const Options& o) {
  using namespace boomsense;
  client::ClientSettings settings;
  if (!o.server.empty()) {
    settings.servers.push_back(client::make_server(o.server[0], o.server[1]));
  } else if (o.count_given) {
    settings.servers = client::count_servers(o.count, o.address, o.base_port);
  } else {
    settings.servers = client::load_servers_file(o.servers_file);
  }
  if (!o.config.empty()) {
    settings.units = client::unit_entries(crane::load_crane_config(o.config));
    if (settings.units.empty()) throw std::runtime_error(o.config + ": [units] maps no unit to a serial");
  }
  const auto bind = daemon::parse_ipv4(o.bind_address);
  if (!bind) throw std::runtime_error(fmt::format("--bind '{}' is not an IPv4 address", o.bind_address));
  settings.bind_address = *bind;
  settings.status_interval_us = (o.no_status || o.live) ? 0 : 1'000'000;
  settings.command_channels = !o.no_commands;
  settings.ping_interval_us = static_cast<int64_t>(o.ping_interval_s * 1e6);
  settings.usb_delay_us = o.usb_delay_us;
  settings.min_turn_us = static_cast<int64_t>(o.min_turn_ms * 1e3);

  // Status and command-channel text: on stdout beside a file recording, on
  // stderr when stdout carries the recording itself.
  const int message_fd = o.output.empty() ? STDERR_FILENO : STDOUT_FILENO;

  int wake[2];
  if (::pipe2(wake, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("pipe2 failed");
  boomsense::cli::wake_on_stop(wake[1]);

  daemon::SystemClock clock;
  MessageLines messages(message_fd);
  // INTERFACES 5: an output that cannot be created fails at start. Flushed
  // 5 times a second (at least once a second is the contract).
  constexpr int64_t kFlush_us = 200'000;
  std::optional<live::LiveSide> live_side;
  std::optional<client::RecordingOutput> output;
  std::optional<client::Client> client;
  // A start that fails leaves nothing behind (issue 24: under systemd each
  // failed restart used to leave an empty NAME_<time>.tsv): the estimator
  // side first (calibration, config, page port, MQTT settings, CAN output),
  // then the recording, then the UDP ports; whatever was created is removed
  // if a later step refuses.
  try {
    if (!o.side.calib.empty()) {
      live::LiveOptions lo = o.side;
      lo.config = o.config;
      lo.terminal_fd = o.live ? message_fd : -1;
      if (!o.mqtt_url.empty()) {
        std::string why;
        const auto endpoint = live::parse_mqtt_url(o.mqtt_url, &why);
        if (!endpoint) throw std::runtime_error(fmt::format("--mqtt '{}' {}", o.mqtt_url, why));
        lo.mqtt.endpoint = *endpoint;
        const crane::CraneConfig crane_cfg = crane::load_crane_config(o.config);
        lo.mqtt.crane_id = crane_id_for(o, crane_cfg);
        lo.mqtt.impact_capacity = static_cast<size_t>(o.mqtt_impact_capacity);
        // Sparkplug B: the command line wins over [telemetry].
        lo.sparkplug.group = !o.sparkplug_group.empty() ? o.sparkplug_group : crane_cfg.sparkplug_group;
        lo.sparkplug.primary_host = !o.sparkplug_host.empty() ? o.sparkplug_host : crane_cfg.sparkplug_host;
        if (lo.sparkplug.group.empty() && !lo.sparkplug.primary_host.empty())
          throw std::runtime_error("a Sparkplug primary host (--sparkplug-host, [telemetry] sparkplug_host) needs a "
                                   "group (--sparkplug GROUP or [telemetry] sparkplug_group)");
      }
      live_side.emplace(lo, clock);
    }
    if (o.output.empty()) {
      output.emplace(STDOUT_FILENO, "stdout", kFlush_us);
    } else {
      output.emplace(client::RecordingOutput::create_file(o.output, std::time(nullptr), kFlush_us));
      daemon::log(daemon::LogLevel::kNotice, "recording to {}", output->name());
    }
    client.emplace(
        settings, *output, [&messages](std::string_view line) { messages.write(line); }, clock);
  } catch (...) {
    if (output) output->abandon();
    if (live_side) live_side->abandon_outputs();
    throw;
  }
  client::Client& c = *client;
  c.set_input_fd(STDIN_FILENO);
  c.set_wake_fd(wake[0]);
  if (live_side) {
    c.set_row_sink(
        [&live_side](size_t server, const protocol::RecordingRow& row) { live_side->estimator().push(server, row); });
    c.set_path_sink([&live_side](const protocol::PathDelayComment& p) {
      live_side->estimator().set_path_delay(p.serial, static_cast<double>(p.min_delay_us) * 1e-6);
    });
  }
  // The views are refreshed between loop turns: a shorter poll timeout.
  const int turn_ms = live_side ? 10 : 100;
  daemon::log(daemon::LogLevel::kNotice, "receiving from {} server(s); type 'quit' or press Ctrl-C to stop",
              settings.servers.size());
  const int64_t end_us = o.duration_s > 0 ? clock.monotonic_us() + static_cast<int64_t>(o.duration_s * 1e6) : 0;
  // systemd (Type=notify): ready once the sockets (UDP, page) and the
  // recording are open; watchdog pings from this loop (a stuck loop is
  // restarted); nothing without NOTIFY_SOCKET.
  daemon::Notifier notifier;
  notifier.ready(fmt::format("receiving from {} server(s)", settings.servers.size()));
  client::ClientStatusLine status_line(clock.monotonic_us());
  while (!boomsense::cli::stop_requested() && !c.quit_requested() && (end_us == 0 || clock.monotonic_us() < end_us)) {
    c.run_once(turn_ms);
    if (live_side) live_side->tick([&c] { return c.server_metrics(); });
    const int64_t now_us = clock.monotonic_us();
    notifier.watchdog(now_us);
    if (notifier.enabled() && status_line.is_due(now_us))
      notifier.status(status_line.line(now_us, c.stats(), c.counts()));
  }
  notifier.stopping("stopping");
  c.drain_and_flush();
  if (live_side) {
    live_side->report();
    live_side.reset();
  }
  const bool ok = output->flush();
  uint64_t lost = 0, dup = 0, foreign = 0, bad = 0, suspect = 0;
  for (const auto& k : c.counts()) {
    lost += k.lost;
    dup += k.duplicates;
    foreign += k.foreign;
    bad += k.malformed;
    suspect += k.suspect;
  }
  daemon::log(daemon::LogLevel::kNotice,
              "stopped: {} frames recorded to {}, lost {}, duplicates {}, foreign {}, bad {}, suspect {}{}",
              output->rows_written(), output->name(), lost, dup, foreign, bad, suspect,
              messages.dropped() > 0 ? fmt::format("; {} status line(s) not shown", messages.dropped()) : "");
  // An error state ends in a non-zero exit: the recording is incomplete.
  if (!ok)
    daemon::log(daemon::LogLevel::kError, "{}: recording incomplete: {} frames received were not written",
                output->name(), output->rows() - output->rows_written());
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  boomsense::daemon::set_log_program("boomsense-client");
  CLI::App app{
      "boomsense-client: receive IMU frames from boomsense-server(s) by UDP and write the recording\n"
      "(13-column TSV) to the terminal or to NAME_<local time>.tsv; a status line every second.\n"
      "Examples: boomsense-client --server 192.168.1.10 50000 --output runs/lift\n"
      "          boomsense-client --count 6 --config crane.toml --output runs/calib\n"
      "          boomsense-client --servers servers.txt\n"
      "          boomsense-client --count 6 --config crane.toml --calib calib --live --http 8080 --output runs/live"};
  Options o;
  auto* server = app.add_option("--server", o.server, "one server: IP PORT")->expected(2)->type_name("IP PORT");
  auto* count = app.add_option("--count", o.count, "N servers at --address, ports --base-port, +2, ...");
  auto* file = app.add_option("--servers", o.servers_file, "file with 'IP PORT' a line ('#' comments)");
  server->excludes(count, file);
  count->excludes(file);
  app.add_option("--output", o.output, "write NAME_<YYYYmmdd-HHMMSS>.tsv (never overwritten) instead of the terminal");
  app.add_option("--config", o.config, "TOML file whose [units] table numbers the units by serial");
  app.add_option("--address", o.address, "address of --count servers")->capture_default_str();
  app.add_option("--base-port", o.base_port, "first port of --count servers")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(1, 65534));
  app.add_option("--bind", o.bind_address, "local address of the UDP sockets")->capture_default_str();
  app.add_option("--duration-s", o.duration_s, "stop after this many seconds (0: until quit/Ctrl-C)")
      ->check(boomsense::cli::in_range(0.0, 31'622'400.0));
  app.add_flag("--no-status", o.no_status, "no status line");
  auto* calib = app.add_option("--calib", o.side.calib,
                               "calibration directory (imu-<serial>.json, pose.json, impacts.json): run the "
                               "estimator online; needs --config with the crane's [units]");
  app.add_flag("--live", o.live, "terminal view redrawn in place (joint angles, units, impacts); needs --calib");
  app.add_option("--http", o.side.http_port, "serve the live page on this TCP port (0: any free port); needs --calib")
      ->check(boomsense::cli::in_range(0, 65535));
  app.add_option("--http-bind", o.side.http_bind, "local address of the page server")->capture_default_str();
  app.add_option("--can-log", o.side.can_log, "follow this growing candump -l file for the CAN reference pose");
  app.add_option("--can-interface", o.side.can_interface,
                 "read the ECU's reference from this SocketCAN interface (CAN_RAW, e.g. can0)")
      ->excludes("--can-log");
  app.add_option("--publish-hz", o.side.publish_hz, "page updates per second")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(1.0, 200.0));
  app.add_flag("--no-command-channel", o.no_commands,
               "do not connect to the servers' TCP PORT+1 (then no path delay is measured)");
  app.add_option("--ping-interval-s", o.ping_interval_s,
                 "time the round trip of a 'ping' on each command channel this often; half the smallest is the "
                 "path delay written as '# path SERIAL min_delay_us N' (0: never)")
      ->capture_default_str()
      ->check(boomsense::cli::zero_or_in_range(0.01, 3600.0));
  app.add_option("--usb-delay-us", o.usb_delay_us,
                 "the USB's own minimum delay from a unit's sample to its server, added to N (no round trip "
                 "sees it; a Teensy on full-speed USB: about 100)")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0, 100000));
  app.add_option("--min-turn-ms", o.min_turn_ms,
                 "take datagrams in batches: a loop turn that received some lasts at least this long (receive "
                 "times stay the kernel's; angles wait at most this; 0: wake for every datagram)")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0.0, 10.0));
  auto* mqtt = app.add_option("--mqtt", o.mqtt_url,
                              "publish pose, impacts, units and status to this MQTT broker: mqtt://HOST[:PORT] "
                              "(1883) or mqtts://HOST[:PORT] (TLS, 8883); needs --calib")
                  ->check([](const std::string& url) {
                    std::string why;
                    return boomsense::live::parse_mqtt_url(url, &why) ? std::string() : why;
                  });
  app.add_option("--crane-id", o.crane_id,
                 "the crane's name in the topics boomsense/<id>/... (default: [telemetry] crane_id of --config, "
                 "else the host name)")
      ->check([](const std::string& id) { return boomsense::crane::crane_id_problem(id); });
  app.add_option("--mqtt-hz", o.side.mqtt_pose_hz, "pose messages per second")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0.1, 200.0));
  boomsense::live::MqttSettings& mq = o.side.mqtt;  // what the broker options set
  auto* mqtt_user = app.add_option("--mqtt-user", mq.username, "user name at the broker");
  // Every option that names a file is checked here: missing or unreadable is
  // a usage error naming the file (exit 2); so are options that need another.
  app.add_option("--mqtt-password-file", o.mqtt_password_file,
                 "file whose one line is the password (kept off the command line); needs --mqtt-user")
      ->check(boomsense::cli::readable_file())
      ->needs(mqtt_user);
  auto* cafile = app.add_option("--mqtt-cafile", mq.ca_file,
                                "PEM file of the CA(s) to trust (mqtts://; default: the system's)")
                     ->check(boomsense::cli::readable_file());
  auto* capath = app.add_option("--mqtt-capath", mq.ca_path, "directory of CA certificates to trust (mqtts://)")
                     ->check(boomsense::cli::readable_directory());
  auto* cert = app.add_option("--mqtt-cert", mq.cert_file, "client certificate, PEM (mqtts://, with --mqtt-key)")
                   ->check(boomsense::cli::readable_file());
  auto* key = app.add_option("--mqtt-key", mq.key_file, "client private key, PEM (mqtts://, with --mqtt-cert)")
                  ->check(boomsense::cli::readable_file());
  cert->needs(key);
  key->needs(cert);
  auto* insecure =
      app.add_flag("--mqtt-insecure", mq.tls_insecure, "do not check the broker certificate's host name (tests only)");
  app.add_option("--mqtt-impact-queue", o.mqtt_impact_capacity,
                 "impacts kept while the broker is away (the oldest beyond are dropped, and said)")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(1, 1'000'000));
  auto* sparkplug = app.add_option("--sparkplug", o.sparkplug_group,
                                   "speak Sparkplug B 3.0 on the --mqtt channel, in this group: the crane an edge "
                                   "node (--crane-id), its units and boom devices (instead of the boomsense/ JSON "
                                   "topics; default: [telemetry] sparkplug_group of --config; docs/mqtt.md)")
                       ->check([](const std::string& id) { return boomsense::crane::crane_id_problem(id); });
  auto* sparkplug_host =
      app.add_option("--sparkplug-host", o.sparkplug_host,
                     "the primary host's id: births wait for its STATE online, and the node dies and reconnects "
                     "when it goes offline (default: [telemetry] sparkplug_host)")
          ->check([](const std::string& id) { return boomsense::crane::crane_id_problem(id); });
  auto* can_out = app.add_option("--can-out-log", o.side.can_out_log,
                                 "write the estimated pose as J1939 frames in candump -l text to this file (a new "
                                 "one: FILE-1, FILE-2 ... if taken) or FIFO (never waited for: what it cannot take is "
                                 "dropped and counted; crane TOML [can.output]; docs/can-output.md); needs --calib");
  app.add_option("--can-out-interface", o.side.can_out_interface,
                 "send the estimated pose on this SocketCAN interface (e.g. can0); needs --calib")
      ->excludes(can_out);
  app.add_option("--can-out-hz", o.side.can_out_hz, "pose messages per second on CAN")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(1.0, 1000.0));
  try {
    app.parse(argc, argv);
    o.count_given = count->count() > 0;
    if (o.server.empty() && !o.count_given && o.servers_file.empty())
      throw CLI::RequiredError("one of --server IP PORT, --count N or --servers FILE");
    if (calib->count() > 0 && o.config.empty()) throw CLI::RequiredError("--config CRANE.toml (with --calib)");
    if (mqtt->count() == 0) {
      for (const CLI::Option* opt : {mqtt_user, cafile, capath, cert, key, insecure, sparkplug, sparkplug_host})
        if (opt->count() > 0) throw CLI::ValidationError(opt->get_name(), "needs --mqtt");
    } else if (o.mqtt_url.rfind("mqtts://", 0) != 0) {
      for (const CLI::Option* opt : {cafile, capath, cert, key, insecure})
        if (opt->count() > 0) throw CLI::ValidationError(opt->get_name(), "needs an mqtts:// broker (TLS)");
    }
    if (!o.mqtt_password_file.empty()) {
      try {
        o.side.mqtt.password = read_secret_file(o.mqtt_password_file);
      } catch (const std::exception& e) {
        throw CLI::ValidationError("--mqtt-password-file", e.what());
      }
    }
    const boomsense::live::LiveOptions& s = o.side;
    if (s.calib.empty() && (o.live || s.http_port >= 0 || !s.can_log.empty() || !s.can_interface.empty() ||
                            mqtt->count() > 0 || !s.can_out_log.empty() || !s.can_out_interface.empty()))
      throw CLI::RequiredError(
          "--calib DIR (with --live, --http, --can-log, --can-interface, --mqtt, --can-out-log or --can-out-interface)");
  } catch (const CLI::ParseError& e) {
    return boomsense::cli::exit_for(app, e, "boomsense-client");
  }
  boomsense::cli::install_stop_signals(boomsense::cli::OnStopSignal::kInterrupt);
  try {
    return run(o);
  } catch (const std::exception& e) {
    boomsense::daemon::log(boomsense::daemon::LogLevel::kError, "{}", boomsense::protocol::plain_reason(e.what()));
    return 1;
  }
}
