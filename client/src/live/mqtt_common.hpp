// What the two MQTT publishers (JSON topics, Sparkplug B) share inside the
// live library: libmosquitto's set-up and its texts made clauses of ours,
// one connection's handle and the callbacks every connection needs, the
// publisher thread's wake-up and sleep, the back-off between attempts, and
// the thread's start and stop.
#pragma once

#include <mosquitto.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>

#include "boomsense/live/mqtt_publisher.hpp"

namespace boomsense::live::detail {

using Clock = std::chrono::steady_clock;

void lib_init();
// A library's message as a clause of ours: no trailing '.', no "Connection Refused: ".
std::string clause(std::string text);
// MQTT 3.1.1, the will (QoS 1), user and password, TLS; the problem, or empty.
std::string configure(mosquitto* mosq, const MqttSettings& st, const std::string& will_topic,
                      std::string_view will_payload, bool will_retain);
// mqtt://HOST:PORT or mqtts://[V6]:PORT, as the log names the broker.
std::string broker_url(const MqttEndpoint& endpoint);
// The warning when the broker is lost or cannot be had (once an outage):
// what `dropped` (the pose messages) and the impacts do meanwhile.
void warn_broker_down(const std::string& where, const std::string& reason, std::string_view dropped,
                      double retry_max_s);

// One connection's libmosquitto handle and what its callbacks report. Lives
// on the publisher thread only (callbacks run inside mosquitto_loop_read /
// _write / _misc there). A publisher's session derives from it; create()
// makes the Connection the handle's user data (what the callbacks get).
struct Connection {
  mosquitto* mosq = nullptr;
  bool connected = false;
  bool failed = false;
  std::string failure;
  int loop_rc = MOSQ_ERR_SUCCESS;
  Clock::time_point started;

  Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  virtual ~Connection();
  // A new handle for `st.client_id`, the connect and disconnect callbacks
  // set; false when libmosquitto cannot make one.
  bool create(const MqttSettings& st);
  // The blocking TCP connect (mosquitto_loop needs mosquitto_connect; the
  // CONNACK arrives in the loop); the problem, or nullopt.
  std::optional<std::string> connect(const MqttSettings& st);
  // Why this connection is over (failed, the loop's error, no CONNACK within
  // 5 s), or nullopt while it is fine.
  std::optional<std::string> problem() const;
};

// The thread's side of a publisher that the client's side shares: a mutex,
// an eventfd to wake the thread, and the stop handshake. The thread holds a
// reference too: if it is stuck in a blocking connect (an unreachable
// broker's TCP timeout) when the client stops, the destructor leaves it
// behind instead of waiting, and nothing it touches is freed under it.
struct PublisherShared {
  std::mutex mutex;
  int wake_fd = -1;  // eventfd: a payload was handed over, or stop
  bool stopping = false;
  bool finished = false;
  std::condition_variable finished_cv;

  PublisherShared();  // throws std::runtime_error when no eventfd can be had
  PublisherShared(const PublisherShared&) = delete;
  PublisherShared& operator=(const PublisherShared&) = delete;
  ~PublisherShared();
  void wake() const;
};

// Hands an impact to the publisher thread. At most `capacity` stay
// undelivered: queued here plus in flight on the thread (`pending` counts
// both, the thread takes off what the broker acknowledged); beyond that the
// oldest still queued is dropped. Returns true when one was.
template <typename T>
bool queue_undelivered(std::deque<T>& queue, T item, size_t capacity, uint64_t& pending, uint64_t& dropped) {
  const bool drop = pending >= capacity && !queue.empty();
  if (drop) {
    queue.pop_front();
    ++dropped;
    --pending;
  }
  queue.push_back(std::move(item));
  ++pending;
  return drop;
}

// What one round of a publisher thread sent and dropped; added to the
// publisher's counters (either Stats: the same names) under its lock.
struct RoundCounts {
  uint64_t pose_sent = 0, pose_dropped = 0, units_sent = 0, units_dropped = 0, impacts_sent = 0;
  template <typename Stats>
  void add_to(Stats& stats) const {
    stats.pose_published += pose_sent;
    stats.pose_dropped += pose_dropped;
    stats.units_published += units_sent;
    stats.units_dropped += units_dropped;
    stats.impacts_published += impacts_sent;
  }
};

// A copy of a publisher's counters, taken under its lock.
template <typename Shared>
auto locked_stats(Shared& shared) {
  std::lock_guard lock(shared.mutex);
  return shared.stats;
}

// Runs `body` on a new thread that keeps `shared` alive and says when it is done.
template <typename Shared, typename Body>
std::thread start_publisher_thread(std::shared_ptr<Shared> shared, Body body) {
  return std::thread([shared = std::move(shared), body] {
    body(*shared);
    std::lock_guard lock(shared->mutex);
    shared->finished = true;
    shared->finished_cv.notify_all();
  });
}
// Asks the thread to stop and joins it within `budget` (+0.3 s); a thread
// still in a blocking connect then is detached, and that is said.
void stop_publisher_thread(PublisherShared& shared, std::thread& thread, std::chrono::milliseconds budget,
                           const MqttEndpoint& endpoint);

// Sleeps until there is work: a payload handed over (the eventfd), the
// broker's socket readable (or writable while a packet is half sent), the
// keepalive's time (mosquitto_loop_misc, at least once a second) or
// `next_attempt` when there is no connection. No polling: an idle publisher
// costs nothing. Services the connection's socket and sets its loop_rc.
void wait_and_service(int wake_fd, Connection* connection, Clock::time_point next_attempt);

// Reconnection with exponential back-off: retry_initial_s doubling up to retry_max_s.
class Backoff {
 public:
  explicit Backoff(const MqttSettings& st)
      : initial_(st.retry_initial_s), max_(st.retry_max_s), delay_(initial_), next_(Clock::now()) {}
  // An attempt failed: the next one waits the delay, which doubles.
  void failed() {
    next_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(delay_);
    delay_ = std::min(delay_ * 2.0, max_);
  }
  // A connection held: back to the first delay.
  void reset() { delay_ = initial_; }
  bool due() const { return Clock::now() >= next_; }
  Clock::time_point next_attempt() const { return next_; }

 private:
  std::chrono::duration<double> initial_, max_, delay_;
  Clock::time_point next_;
};

}  // namespace boomsense::live::detail
