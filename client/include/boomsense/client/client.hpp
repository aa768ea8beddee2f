// The client's single-threaded loop (design document 3.3.3): poll every
// server's UDP socket, every command-channel connection (CommandClient), the
// user's input and a wake-up descriptor; record each new frame once; print
// the status line every second. The datagram -> row logic is RowIngest
// (testable without sockets); this class is the socket and timer edge. Time
// comes from the Clock; the kernel's receive stamp (SO_TIMESTAMP,
// CLOCK_REALTIME) is the recv_* of a row.
#pragma once

#include <poll.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boomsense/client/command_client.hpp"
#include "boomsense/client/metrics.hpp"
#include "boomsense/client/recording_output.hpp"
#include "boomsense/client/row_ingest.hpp"
#include "boomsense/client/server_list.hpp"
#include "boomsense/client/status_board.hpp"
#include "boomsense/daemon/clock.hpp"

namespace boomsense::client {

struct ClientSettings {
  std::vector<ServerEndpoint> servers;
  std::vector<UnitEntry> units;               // empty: units in server order
  in_addr bind_address{};                     // UDP sockets bind here (INADDR_ANY)
  int64_t status_interval_us = 1'000'000;     // 0: no status line
  int64_t reconnect_interval_us = 2'000'000;  // command channel retries
  bool command_channels = true;
  // Path delay (INTERFACES section 2, `# path SERIAL min_delay_us N`): a
  // `ping` on each command channel this often (0: none); N is half the
  // smallest round trip of the last path_window_s plus usb_delay_us, the
  // USB's own minimum from the unit's sample to the server's read, which no
  // round trip can see (a Teensy on full-speed USB: about 100 us).
  int64_t ping_interval_us = 2'000'000;
  double path_window_s = 600.0;
  int64_t usb_delay_us = 0;
  int64_t path_change_us = 2;  // a new `# path` line when N changed by at least this
  // A turn that received datagrams lasts at least this long (the rest of it
  // asleep), so the datagrams of 6 units x 1 kHz are taken a batch per wake-up
  // instead of one wake-up each: most of an idle client's CPU is those
  // wake-ups. Receive times stay the kernel's (SCM_TIMESTAMP); only the way
  // to the estimator is delayed, by at most this. No pause while a ping of
  // the path-delay measurement awaits its pong. 0: wake for every datagram.
  int64_t min_turn_us = 0;
};

class Client {
 public:
  // `messages`: where status lines and command-channel text go (one line per
  // call, without newline). Throws std::runtime_error if a UDP port cannot
  // be bound ("UDP port 50000: Address already in use").
  Client(const ClientSettings& settings, RecordingOutput& output, std::function<void(std::string_view)> messages,
         const daemon::Clock& clock);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Extra descriptors: user input (lines; `quit` stops, any other line is
  // sent to every server's command channel) and a wake-up pipe (any byte
  // makes run_once return so the caller can check its stop flag).
  void set_input_fd(int fd) { input_fd_ = fd; }
  void set_wake_fd(int fd) { wake_fd_ = fd; }

  // Called for every row right after it is appended to the recording (the
  // online estimator's input), with the index of the server it came from.
  // The recording is written first, so a slow sink delays but never loses
  // or reorders a row.
  using RowSink = std::function<void(size_t server_index, const protocol::RecordingRow& row)>;
  void set_row_sink(RowSink sink) { row_sink_ = std::move(sink); }

  // Called with every `# path` line written (before the rows it applies
  // to), so the online estimator aligns the clocks as a replay will.
  using PathSink = std::function<void(const protocol::PathDelayComment& comment)>;
  void set_path_sink(PathSink sink) { path_sink_ = std::move(sink); }
  // The path delay of server i as last written (N of its `# path` lines).
  std::optional<int64_t> path_delay_us(size_t server) const { return path_us_[server]; }

  void run_once(int timeout_ms);
  bool quit_requested() const { return quit_; }

  // Reads every datagram already queued, then flushes the recording.
  void drain_and_flush();

  // Sends one line to every connected command channel.
  void send_command(std::string_view line);

  const std::vector<ServerStats>& stats() const { return ingest_.stats(); }
  std::vector<StatusBoard::ServerCounts> counts() const { return ingest_.counts(); }
  // Per server, for GET /metrics (metrics.hpp).
  std::vector<ServerMetrics> server_metrics() const;

 private:
  void receive(size_t server_index, int budget);
  void handle_datagram(size_t server_index, const uint8_t* data, size_t size, int64_t recv_us);
  void read_input();
  void on_path_delay(size_t server, double one_way_s);
  void write_path(uint32_t serial, int64_t min_delay_us);

  ClientSettings settings_;
  RecordingOutput& output_;
  std::function<void(std::string_view)> messages_;
  const daemon::Clock& clock_;
  std::vector<int> udp_fds_;
  RowIngest ingest_;
  std::vector<bool> warned_malformed_;
  CommandClient commands_;
  StatusBoard board_;
  RowSink row_sink_;
  PathSink path_sink_;
  std::vector<std::optional<int64_t>> path_us_;  // per server: N as last written
  std::vector<std::vector<uint32_t>> serials_;   // per server: the units seen from it
  int input_fd_ = -1;
  int wake_fd_ = -1;
  std::string input_;
  bool quit_ = false;
  int64_t next_status_us_ = 0;
  std::vector<pollfd> fds_;
};

}  // namespace boomsense::client
