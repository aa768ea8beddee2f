// The server's single-threaded loop: poll the serial line and the command
// channel; stamp and forward frames; reopen a lost device. Time comes from
// the Clock, so a test can drive reopen timing; the loop runs one turn per
// run_once() call.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <memory>
#include <string>

#include "boomsense/daemon/clock.hpp"
#include "boomsense/server/command_channel.hpp"
#include "boomsense/server/forwarder.hpp"
#include "boomsense/server/serial_line.hpp"

namespace boomsense::server {

struct ServerSettings {
  size_t packet_size = protocol::kSingleFrameDatagramSize;
  int64_t reopen_interval_us = 500'000;              // INTERFACES 5: retried at least every 0.5 s
  size_t max_connections = 32;                       // INTERFACES 5: at least 16
  int64_t idle_timeout_us = kDefaultIdleTimeout_us;  // a command connection silent this long is closed
  uint32_t session_id = 0;
};

struct ServerStatus {
  protocol::FrameDecoderStats decoder;
  ForwarderStats forwarder;
  uint64_t reconnects = 0;
  uint64_t device_losses = 0;
  int64_t uptime_us = 0;
  bool device_open = false;
  size_t connections = 0;
  uint64_t connections_accepted = 0, connections_refused = 0, connections_timed_out = 0, command_lines = 0;
};

class Server {
 public:
  // `command_listen_fd`: a listening TCP socket (owned from here on), or -1
  // for none. The serial line must already be open (the caller decides what
  // a device missing at start means: for the daemon, an error exit).
  Server(const ServerSettings& settings, SerialLine& line, DatagramSink& sink, int command_listen_fd,
         const daemon::Clock& clock);

  // One turn: waits at most `timeout_ms` for input, then services it.
  void run_once(int timeout_ms);

  ServerStatus status() const;
  // The reply to one command-channel line.
  std::string handle_command(std::string_view line) const;
  // The `metrics` reply: Prometheus text format 0.0.4, its last line `# EOF`
  // (docs/acquisition.md, command channel).
  std::string metrics_text() const;
  const ServerSettings& settings() const { return settings_; }
  const std::string& device_name() const { return line_.name(); }

 private:
  void read_line(short revents);
  void lose_device(const std::string& reason);
  void try_reopen();

  ServerSettings settings_;
  SerialLine& line_;
  Forwarder forwarder_;
  std::unique_ptr<CommandChannel> commands_;
  const daemon::Clock& clock_;
  int64_t start_us_;
  int64_t next_reopen_us_ = 0;
  uint64_t reconnects_ = 0;
  uint64_t device_losses_ = 0;
  std::string last_open_error_;
  std::vector<pollfd> fds_;
  std::vector<uint8_t> read_buffer_;
};

}  // namespace boomsense::server
