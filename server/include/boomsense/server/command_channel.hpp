// TCP command channel on PORT+1: a line protocol. Every received line is
// logged (design document 3.3.2: the server prints what arrives there) and
// answered by the handler; the channel never blocks the forwarding loop:
// sockets are nonblocking, a line is at most kMaxLineBytes (a longer one
// closes that connection), a peer that does not read its replies is dropped
// once kMaxPendingReplyBytes are queued, and a connection beyond the limit
// closes one silent the longest, preferring those that never sent a line
// (with an error line; refused only when every slot is finishing replies). A connection that sends nothing for
// the idle timeout is closed (with an error line), so idle or half-open peers
// cannot hold the connection slots, not even until their timeout.
#pragma once

#include <poll.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace boomsense::server {

inline constexpr size_t kMaxLineBytes = 4096;
inline constexpr size_t kMaxPendingReplyBytes = 64 * 1024;
inline constexpr int64_t kDefaultIdleTimeout_us = 60'000'000;  // the client pings every 2 s

// The line handling of one connection without its socket (fuzzed in
// fuzz/fuzz_command_lines.cpp): bytes in as they arrive, complete lines out,
// each without its LF and without a CR before it.
class CommandLineBuffer {
 public:
  enum class Result : uint8_t { kOk, kOverlong };
  // Appends `bytes` and calls on_line(std::string_view) for every line they
  // complete. kOverlong: a line is longer than kMaxLineBytes (no line from it
  // on is delivered; the caller closes the connection).
  template <typename OnLine>
  Result append(std::string_view bytes, OnLine&& on_line);
  size_t pending_bytes() const { return in_.size(); }
  void clear() { in_.clear(); }

 private:
  std::string in_;
};

template <typename OnLine>
CommandLineBuffer::Result CommandLineBuffer::append(std::string_view bytes, OnLine&& on_line) {
  in_.append(bytes);
  size_t start = 0;
  for (;;) {
    const size_t nl = in_.find('\n', start);
    if (nl == std::string::npos) break;
    std::string_view line(in_.data() + start, nl - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.size() > kMaxLineBytes) break;  // handled below as over-long
    on_line(line);
    start = nl + 1;
  }
  in_.erase(0, start);
  if (in_.size() > kMaxLineBytes + 2) {
    in_.clear();
    return Result::kOverlong;
  }
  return Result::kOk;
}

class CommandChannel {
 public:
  // Returns the reply to one line (without the newline); "" sends nothing.
  using Handler = std::function<std::string(std::string_view line)>;

  // Takes ownership of a listening, nonblocking socket.
  CommandChannel(int listen_fd, size_t max_connections, Handler handler,
                 int64_t idle_timeout_us = kDefaultIdleTimeout_us);
  ~CommandChannel();
  CommandChannel(const CommandChannel&) = delete;
  CommandChannel& operator=(const CommandChannel&) = delete;

  // Appends the descriptors to poll; call service() with the same vector
  // (from index `first`) after poll() returned.
  void add_poll_fds(std::vector<pollfd>& fds) const;
  // `now_us`: the monotonic clock (time is an argument).
  void service(const std::vector<pollfd>& fds, size_t first, int64_t now_us);

  size_t connection_count() const { return connections_.size(); }
  uint64_t connections_accepted() const { return accepted_; }
  uint64_t connections_refused() const { return refused_; }
  // Closed to make room for a new one when the limit was reached (the longest silent).
  uint64_t connections_evicted() const { return evicted_; }
  uint64_t lines_received() const { return lines_; }
  uint64_t connections_timed_out() const { return timed_out_; }

 private:
  struct Connection {
    int fd = -1;
    std::string peer;
    CommandLineBuffer in;
    std::string out;
    bool closing = false;  // close once `out` is written
    int64_t last_heard_us = 0;
    bool talked = false;  // sent at least one whole line
  };

  void accept_all();
  // Returns false when the connection is to be closed now.
  bool read_from(Connection& c);
  bool write_to(Connection& c);

  int listen_fd_;
  size_t max_connections_;
  Handler handler_;
  int64_t idle_timeout_us_;
  int64_t now_us_ = 0;
  std::vector<Connection> connections_;
  uint64_t accepted_ = 0;
  uint64_t refused_ = 0;
  uint64_t evicted_ = 0;
  uint64_t lines_ = 0;
  uint64_t timed_out_ = 0;
};

}  // namespace boomsense::server
