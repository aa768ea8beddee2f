// The client's side of the servers' TCP command channels (PORT+1): one
// nonblocking connection per server, retried every reconnect_interval when
// refused or lost; every line a server sends is handed to `on_line`; lines
// typed by the user go to every connected server. Readiness comes from the
// caller's poll loop (add_poll_fds / service); time from the Clock.
#pragma once

#include <poll.h>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "boomsense/client/server_list.hpp"
#include "boomsense/daemon/clock.hpp"

namespace boomsense::client {

class CommandClient {
 public:
  // on_line(server index, line) for each line a server sends (a line over
  // 4 KiB is cut and handed on as it is).
  using LineSink = std::function<void(size_t server, std::string_view line)>;

  CommandClient(const std::vector<ServerEndpoint>& servers, int64_t reconnect_interval_us, const daemon::Clock& clock,
                LineSink on_line);
  ~CommandClient();
  CommandClient(const CommandClient&) = delete;
  CommandClient& operator=(const CommandClient&) = delete;

  // Starts connections that are due (never connected, or retry time passed).
  void connect_due();
  // One pollfd per server (fd -1 when not connected: poll ignores it).
  void add_poll_fds(std::vector<pollfd>& fds) const;
  // After poll: fds[first + i] belongs to server i.
  void service(const std::vector<pollfd>& fds, size_t first);
  // Queues a line for every connected server.
  void send_to_all(std::string_view line);
  bool connected(size_t server) const { return links_[server].fd >= 0 && links_[server].connected; }

 private:
  struct Link {
    int fd = -1;
    bool connected = false;
    bool warned = false;
    int64_t retry_at_us = 0;
    std::string in;
    std::string out;
  };
  void start_connect(size_t i);
  void drop(size_t i, const std::string& why);
  void service_link(size_t i, short revents);

  std::vector<ServerEndpoint> servers_;
  int64_t reconnect_interval_us_;
  const daemon::Clock& clock_;
  LineSink on_line_;
  std::vector<Link> links_;
};

}  // namespace boomsense::client
