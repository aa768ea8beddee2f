// The client's side of the servers' TCP command channels (PORT+1): one
// nonblocking connection per server, retried every reconnect_interval when
// refused or lost; every line a server sends is handed to `on_line`; lines
// typed by the user go to every connected server. Readiness comes from the
// caller's poll loop (add_poll_fds / service); time from the Clock.
//
// The path delay: every ping_interval the client sends `ping` on each idle
// connection and times the round trip to its `pong` (both times from the
// Clock, realtime, read when the loop handles the sockets); a
// timing::PathDelayEstimator per server keeps half the smallest round trip
// of the last path_window, and on_path_delay hears each change. Replies are
// matched to requests in order (the server answers every line with one
// line, or with a block of lines that starts with `#` and ends with a line
// `# EOF`, as `metrics` does); the client's own `pong`s are not shown, the
// user's are.
#pragma once

#include <poll.h>

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boomsense/client/server_list.hpp"
#include "boomsense/daemon/clock.hpp"
#include "boomsense/timing/path_delay.hpp"

namespace boomsense::client {

class CommandClient {
 public:
  // on_line(server index, line) for each line a server sends (a line over
  // 4 KiB is cut and handed on as it is).
  using LineSink = std::function<void(size_t server, std::string_view line)>;
  // The server's path: half the smallest round trip in the window [s].
  using PathDelaySink = std::function<void(size_t server, double one_way_min_delay_s)>;

  struct Params {
    int64_t reconnect_interval_us = 2'000'000;
    int64_t ping_interval_us = 2'000'000;  // 0: no pings
    double path_window_s = 600.0;          // round trips older than this are forgotten
  };

  CommandClient(const std::vector<ServerEndpoint>& servers, Params params, const daemon::Clock& clock, LineSink on_line,
                PathDelaySink on_path_delay = {});
  ~CommandClient();
  CommandClient(const CommandClient&) = delete;
  CommandClient& operator=(const CommandClient&) = delete;

  // Starts connections that are due (never connected, or retry time passed)
  // and sends the pings that are due.
  void connect_due();
  // One pollfd per server (fd -1 when not connected: poll ignores it).
  void add_poll_fds(std::vector<pollfd>& fds) const;
  // After poll: fds[first + i] belongs to server i.
  void service(const std::vector<pollfd>& fds, size_t first);
  // Queues a line for every connected server.
  void send_to_all(std::string_view line);
  bool connected(size_t server) const { return links_[server].fd >= 0 && links_[server].connected; }
  std::optional<double> path_delay_s(size_t server) const { return paths_[server].one_way_min_delay_s(); }
  uint64_t pings_answered(size_t server) const { return links_[server].pongs; }
  // A ping of the client's own awaits its pong on some link: the loop must
  // not sleep then, or the round trip (and the path delay) grows by the nap.
  bool awaiting_own_ping() const;

 private:
  struct Request {
    bool own_ping = false;  // the client's own ping (its pong is not shown)
    int64_t sent_us = 0;    // realtime
  };
  struct Link {
    int fd = -1;
    bool connected = false;
    bool warned = false;
    int64_t retry_at_us = 0;
    int64_t next_ping_us = 0;
    uint64_t pongs = 0;
    std::string in;
    std::string out;
    std::deque<Request> requests;  // awaiting their reply line, in order
    bool in_block = false;         // inside a multi-line reply (until `# EOF`)
  };
  void start_connect(size_t i);
  void drop(size_t i, const std::string& why);
  void service_link(size_t i, short revents);
  void ping(size_t i, int64_t now_mono_us);
  void reply(size_t i, std::string_view line);

  std::vector<ServerEndpoint> servers_;
  Params params_;
  const daemon::Clock& clock_;
  LineSink on_line_;
  PathDelaySink on_path_delay_;
  std::vector<Link> links_;
  std::vector<timing::PathDelayEstimator> paths_;
};

}  // namespace boomsense::client
