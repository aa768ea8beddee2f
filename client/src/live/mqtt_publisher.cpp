#include "boomsense/live/mqtt_publisher.hpp"

#include <mosquitto.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/daemon/log.hpp"
#include "mqtt_common.hpp"

namespace boomsense::live {

namespace {

using Clock = std::chrono::steady_clock;

using detail::clause;
using detail::connect_problem;
using detail::lib_init;

constexpr size_t kMaxInflight = 32;             // QoS 1 messages awaiting PUBACK
constexpr auto kConnackTimeout = std::chrono::seconds(5);
constexpr auto kStopBudget = std::chrono::milliseconds(500);

}  // namespace

std::optional<MqttEndpoint> parse_mqtt_url(std::string_view url, std::string* why) {
  auto fail = [&](std::string reason) -> std::optional<MqttEndpoint> {
    if (why) *why = std::move(reason);
    return std::nullopt;
  };
  MqttEndpoint e;
  std::string_view rest;
  if (url.substr(0, 7) == "mqtt://") {
    rest = url.substr(7);
  } else if (url.substr(0, 8) == "mqtts://") {
    rest = url.substr(8);
    e.tls = true;
    e.port = 8883;
  } else {
    return fail("must start with mqtt:// or mqtts://");
  }
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  if (rest.find('/') != std::string_view::npos || rest.find('@') != std::string_view::npos)
    return fail("takes HOST[:PORT] only (user and password have their own options)");
  std::string_view host = rest;
  bool bracketed = false;
  if (!rest.empty() && rest.front() == '[') {  // [IPv6]:PORT (RFC 3986 3.2.2)
    const size_t close = rest.find(']');
    if (close == std::string_view::npos) return fail("has an unclosed '['");
    host = rest.substr(1, close - 1);
    rest = rest.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') return fail("has text after ']'");
    bracketed = true;
  } else {
    const size_t colon = rest.find(':');
    host = rest.substr(0, colon);
    rest = colon == std::string_view::npos ? std::string_view{} : rest.substr(colon);
    if (rest.find(':', 1) != std::string_view::npos)
      return fail("has more than one ':' (an IPv6 address goes in brackets: mqtt://[::1]:1883)");
  }
  if (host.empty()) return fail("has no host");
  for (const char c : host) {
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    const bool hex = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
    const bool ok = bracketed ? hex || c == ':' || c == '.' : alnum || c == '-' || c == '.' || c == '_';
    if (!ok) {
      const auto u = static_cast<unsigned char>(c);
      const std::string shown = u >= 0x20 && u < 0x7F ? fmt::format("'{}'", c) : fmt::format("byte 0x{:02x}", u);
      return fail(fmt::format("has {} in its {}", shown,
                              bracketed ? "IPv6 address (hex digits, ':' and '.' only)"
                                        : "host name (letters, digits, '-', '.' and '_' only)"));
    }
  }
  if (bracketed && host.find(':') == std::string_view::npos)
    return fail("has brackets around something that is not an IPv6 address");
  if (!rest.empty()) {
    const std::string_view digits = rest.substr(1);
    if (digits.empty() || digits.size() > 5 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return fail("has a port that is not a number 1..65535");
    const int port = std::stoi(std::string(digits));
    if (port < 1 || port > 65535) return fail("has a port that is not a number 1..65535");
    e.port = port;
  }
  e.host = std::string(host);
  return e;
}

namespace detail {

void lib_init() {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
}

// A library's message as a clause of ours: no trailing '.', no "Connection
// Refused: " prefix (our text says "refused" already).
std::string clause(std::string text) {
  while (!text.empty() && (text.back() == '.' || text.back() == ' ')) text.pop_back();
  static constexpr std::string_view kRefused = "Connection Refused: ";
  if (text.rfind(kRefused, 0) == 0) text.erase(0, kRefused.size());
  return text;
}

// Why mosquitto_connect failed, read at once (errno is the failed call's).
std::string connect_problem(int rc, int err, const std::string& host) {
  if (rc == MOSQ_ERR_EAI) return fmt::format("cannot resolve the host name '{}'", host);
  if (rc == MOSQ_ERR_ERRNO) return err != 0 ? std::string(std::strerror(err)) : std::string("cannot connect");
  return clause(mosquitto_strerror(rc));
}

}  // namespace detail

// What the client's thread and the publisher thread share. The thread holds
// a reference too: if it is stuck in a blocking connect (an unreachable
// broker's TCP timeout) when the client stops, the destructor leaves it
// behind instead of waiting, and nothing it touches is freed under it.
struct MqttPublisher::Shared {
  MqttSettings settings;
  std::string topic_prefix;
  std::mutex mutex;
  int wake_fd = -1;  // eventfd: a payload was handed over, or stop
  ~Shared() {
    if (wake_fd >= 0) ::close(wake_fd);
  }
  void wake() const {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd, &one, sizeof one);
  }
  std::deque<std::string> poses, units;  // newest last; bounded by queue_capacity
  std::deque<std::string> impacts;       // not yet handed to the broker; bounded
  bool stopping = false;
  bool finished = false;
  std::condition_variable finished_cv;
  MqttStats stats;
};

namespace {

// One connection's libmosquitto handle and what its callbacks report. Lives
// on the publisher thread only (callbacks run inside mosquitto_loop_read /
// _write / _misc there).
struct Session {
  mosquitto* mosq = nullptr;
  bool connected = false;
  bool failed = false;
  std::string failure;
  std::map<int, std::string> inflight;  // mid -> payload, QoS 1 awaiting PUBACK
  uint64_t acknowledged = 0;
  int loop_rc = MOSQ_ERR_SUCCESS;
  Clock::time_point started;

  ~Session() {
    if (mosq) mosquitto_destroy(mosq);
  }
};

void on_connect(mosquitto*, void* obj, int rc) {
  auto* s = static_cast<Session*>(obj);
  if (rc == 0) {
    s->connected = true;
  } else {
    s->failed = true;
    s->failure = "refused the connection: " + clause(mosquitto_connack_string(rc));
  }
}

void on_disconnect(mosquitto*, void* obj, int rc) {
  auto* s = static_cast<Session*>(obj);
  if (rc != 0) {
    s->failed = true;
    if (s->failure.empty()) s->failure = s->connected ? "connection lost" : "connection closed";
  }
  s->connected = false;
}

void on_publish(mosquitto*, void* obj, int mid) {
  auto* s = static_cast<Session*>(obj);
  if (s->inflight.erase(mid) > 0) ++s->acknowledged;
}

// Applies the settings to a new handle; returns the problem, or empty.
std::string configure(mosquitto* mosq, const MqttSettings& st, const std::string& status_topic) {
  return detail::configure(mosq, st, status_topic, "offline", true);
}

}  // namespace

std::string detail::configure(mosquitto* mosq, const MqttSettings& st, const std::string& will_topic,
                              std::string_view will_payload, bool will_retain) {
  mosquitto_int_option(mosq, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  if (mosquitto_will_set(mosq, will_topic.c_str(), static_cast<int>(will_payload.size()), will_payload.data(), 1,
                         will_retain) != MOSQ_ERR_SUCCESS)
    return "cannot set the last will";
  if (!st.username.empty() &&
      mosquitto_username_pw_set(mosq, st.username.c_str(), st.password.empty() ? nullptr : st.password.c_str()) !=
          MOSQ_ERR_SUCCESS)
    return "--mqtt-user: refused by libmosquitto";
  if (st.endpoint.tls) {
    if (st.ca_file.empty() && st.ca_path.empty()) {
      mosquitto_int_option(mosq, MOSQ_OPT_TLS_USE_OS_CERTS, 1);
    } else {
      const int rc = mosquitto_tls_set(mosq, st.ca_file.empty() ? nullptr : st.ca_file.c_str(),
                                       st.ca_path.empty() ? nullptr : st.ca_path.c_str(),
                                       st.cert_file.empty() ? nullptr : st.cert_file.c_str(),
                                       st.key_file.empty() ? nullptr : st.key_file.c_str(), nullptr);
      if (rc != MOSQ_ERR_SUCCESS) {
        std::string files;
        for (const auto& [opt, value] :
             {std::pair{"--mqtt-cafile", &st.ca_file}, std::pair{"--mqtt-capath", &st.ca_path},
              std::pair{"--mqtt-cert", &st.cert_file}, std::pair{"--mqtt-key", &st.key_file}})
          if (!value->empty()) files += fmt::format("{}{} {}", files.empty() ? "" : ", ", opt, *value);
        return fmt::format("{}: refused by libmosquitto ({}): not a readable PEM certificate or key?", files,
                           clause(mosquitto_strerror(rc)));
      }
    }
    if (st.tls_insecure) mosquitto_tls_insecure_set(mosq, true);
  }
  return {};
}

MqttPublisher::MqttPublisher(MqttSettings settings) : settings_(std::move(settings)), shared_(std::make_shared<Shared>()) {
  lib_init();
  if (settings_.client_id.empty()) settings_.client_id = "boomsense-" + settings_.crane_id;
  if (!settings_.endpoint.tls && (!settings_.ca_file.empty() || !settings_.ca_path.empty() ||
                                  !settings_.cert_file.empty() || !settings_.key_file.empty()))
    throw std::runtime_error("--mqtt-cafile, --mqtt-capath, --mqtt-cert and --mqtt-key need an mqtts:// broker");
  if (settings_.cert_file.empty() != settings_.key_file.empty())
    throw std::runtime_error("--mqtt-cert and --mqtt-key go together");
  // Settings libmosquitto refuses are errors at start, not at the first connection.
  {
    Session probe;
    probe.mosq = mosquitto_new(settings_.client_id.c_str(), true, &probe);
    if (!probe.mosq) throw std::runtime_error("MQTT: cannot create a libmosquitto client");
    const std::string problem = configure(probe.mosq, settings_, topic("status"));
    if (!problem.empty()) throw std::runtime_error("MQTT: " + problem);
  }
  shared_->wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (shared_->wake_fd < 0) throw std::runtime_error(std::string("MQTT: eventfd: ") + std::strerror(errno));
  shared_->settings = settings_;
  shared_->topic_prefix = topic("");
  thread_ = std::thread([shared = shared_] {
    run_thread(*shared);
    std::lock_guard lock(shared->mutex);
    shared->finished = true;
    shared->finished_cv.notify_all();
  });
}

MqttPublisher::~MqttPublisher() {
  std::unique_lock lock(shared_->mutex);
  shared_->stopping = true;
  shared_->wake();
  const bool done = shared_->finished_cv.wait_for(lock, kStopBudget + std::chrono::milliseconds(300),
                                                  [this] { return shared_->finished; });
  lock.unlock();
  if (done) {
    thread_.join();
  } else {
    daemon::log(daemon::LogLevel::kWarning, "MQTT: still connecting to {}:{} at exit; not waiting for it",
                settings_.endpoint.host, settings_.endpoint.port);
    thread_.detach();  // holds its own reference to the shared state
  }
}

std::string MqttPublisher::topic(std::string_view leaf) const {
  return fmt::format("boomsense/{}/{}", settings_.crane_id, leaf);
}

void MqttPublisher::publish_pose(std::string payload) {
  std::lock_guard lock(shared_->mutex);
  if (shared_->poses.size() >= settings_.queue_capacity) {
    shared_->poses.pop_front();
    ++shared_->stats.pose_dropped;
  }
  shared_->poses.push_back(std::move(payload));
  shared_->wake();
}

void MqttPublisher::publish_units(std::string payload) {
  std::lock_guard lock(shared_->mutex);
  if (shared_->units.size() >= settings_.queue_capacity) {
    shared_->units.pop_front();
    ++shared_->stats.units_dropped;
  }
  shared_->units.push_back(std::move(payload));
  shared_->wake();
}

void MqttPublisher::publish_impact(std::string payload) {
  std::lock_guard lock(shared_->mutex);
  // Bounded: pending here plus in flight on the thread (stats.impacts_pending).
  if (shared_->stats.impacts_pending >= settings_.impact_capacity && !shared_->impacts.empty()) {
    shared_->impacts.pop_front();
    ++shared_->stats.impacts_dropped;
    --shared_->stats.impacts_pending;
    if (shared_->stats.impacts_dropped == 1)
      daemon::log(daemon::LogLevel::kWarning, "MQTT: more than {} impacts undelivered: dropping the oldest",
                  settings_.impact_capacity);
  }
  shared_->impacts.push_back(std::move(payload));
  ++shared_->stats.impacts_pending;
  shared_->wake();
}

MqttStats MqttPublisher::stats() const {
  std::lock_guard lock(shared_->mutex);
  return shared_->stats;
}

void MqttPublisher::run_thread(Shared& sh) {
  const MqttSettings& st = sh.settings;
  const std::string status_topic = sh.topic_prefix + "status", pose_topic = sh.topic_prefix + "pose",
                    units_topic = sh.topic_prefix + "units", impact_topic = sh.topic_prefix + "impact";
  const bool v6 = st.endpoint.host.find(':') != std::string::npos;
  const std::string where = fmt::format("{}://{}{}{}:{}", st.endpoint.tls ? "mqtts" : "mqtt", v6 ? "[" : "",
                                        st.endpoint.host, v6 ? "]" : "", st.endpoint.port);
  std::unique_ptr<Session> session;
  std::deque<std::string> to_resend;  // impacts that were in flight on a lost connection
  auto delay = std::chrono::duration<double>(st.retry_initial_s);
  Clock::time_point next_attempt = Clock::now();
  bool said_down = false;
  bool ever_connected = false;
  bool announced = false;  // this session's connection was handled (status online, stats)
  // A connection the broker closes soon after accepting it, again and
  // again, is most often another client with our client id (two clients
  // with one crane id take the connection from each other; MQTT 3.1.1 says
  // nothing of why). Only a connection that lasted kStable resets the
  // back-off, so such a pair slows down instead of flipping for ever, and it
  // is said once.
  constexpr auto kStable = std::chrono::seconds(5);
  constexpr int kShortInARow = 3;
  Clock::time_point connected_at{};
  bool stable = false;
  int short_in_a_row = 0;
  bool said_taken_over = false;

  auto fail = [&](const std::string& reason) {
    const bool was_up = session && announced;
    if (session) {
      for (auto& [mid, payload] : session->inflight) to_resend.push_back(std::move(payload));
      session.reset();
    }
    announced = false;
    if (was_up && !stable) {
      if (++short_in_a_row >= kShortInARow && !said_taken_over) {
        said_taken_over = true;
        daemon::log(daemon::LogLevel::kWarning,
                    "MQTT broker {}: closed the connection {} times in a row within {} s of accepting it: another "
                    "client is probably connected with the same client id '{}' (two clients with one --crane-id?); "
                    "retrying with back-off up to {:.0f} s",
                    where, short_in_a_row, kStable.count(), st.client_id, st.retry_max_s);
      }
    }
    if (!said_down && !said_taken_over) {
      daemon::log(daemon::LogLevel::kWarning,
                  "MQTT broker {}: {}; pose messages are dropped and impacts kept until it is back (retrying with "
                  "back-off up to {:.0f} s)",
                  where, reason, st.retry_max_s);
    }
    said_down = true;
    next_attempt = Clock::now() + std::chrono::duration_cast<Clock::duration>(delay);
    delay = std::min(delay * 2.0, std::chrono::duration<double>(st.retry_max_s));
    std::lock_guard lock(sh.mutex);
    sh.stats.connected = false;
  };

  while (true) {
    // Sleep until there is work: a payload handed over (the eventfd), the
    // broker's socket readable (or writable while a packet is half sent), the
    // keepalive's time (mosquitto_loop_misc, at least once a second) or the
    // next connection attempt. No polling: an idle publisher costs nothing.
    {
      pollfd fds[2] = {{sh.wake_fd, POLLIN, 0}, {-1, 0, 0}};
      nfds_t n = 1;
      int timeout_ms = 1000;
      if (session && mosquitto_socket(session->mosq) >= 0) {
        fds[n++] = {mosquitto_socket(session->mosq),
                    static_cast<short>(POLLIN | (mosquitto_want_write(session->mosq) ? POLLOUT : 0)), 0};
      } else if (!session) {
        const auto until = std::chrono::duration_cast<std::chrono::milliseconds>(next_attempt - Clock::now());
        timeout_ms = static_cast<int>(std::clamp<int64_t>(until.count(), 0, 1000));
      }
      ::poll(fds, n, timeout_ms);
      if (fds[0].revents & POLLIN) {
        uint64_t count = 0;
        [[maybe_unused]] const ssize_t r = ::read(sh.wake_fd, &count, sizeof count);
      }
      if (session) {
        int rc = MOSQ_ERR_SUCCESS;
        if (n > 1 && (fds[1].revents & (POLLIN | POLLERR | POLLHUP))) rc = mosquitto_loop_read(session->mosq, 1);
        if (rc == MOSQ_ERR_SUCCESS && n > 1 && (fds[1].revents & POLLOUT)) rc = mosquitto_loop_write(session->mosq, 1);
        if (rc == MOSQ_ERR_SUCCESS) rc = mosquitto_loop_misc(session->mosq);
        if (n == 1) rc = MOSQ_ERR_NO_CONN;  // the socket is gone
        session->loop_rc = rc;
      }
    }
    if (session) {
      const int rc = session->loop_rc;
      if (session->failed || rc != MOSQ_ERR_SUCCESS) {
        fail(session->failed ? session->failure : clause(mosquitto_strerror(rc)));
      } else if (!session->connected && Clock::now() - session->started > kConnackTimeout) {
        fail("no answer to CONNECT within 5 s");
      }
    }
    std::deque<std::string> poses, units;
    bool stopping = false;
    {
      std::lock_guard lock(sh.mutex);
      poses.swap(sh.poses);
      units.swap(sh.units);
      stopping = sh.stopping;
    }
    const bool up = session && session->connected;
    if (up && !announced) {
      announced = true;
      // This connection's CONNACK arrived (in mosquitto_loop above).
      connected_at = Clock::now();
      stable = false;
      mosquitto_publish(session->mosq, nullptr, status_topic.c_str(), 6, "online", 1, true);
      if (!ever_connected)
        daemon::log(daemon::LogLevel::kNotice, "MQTT: publishing to {} under boomsense/{}/", where, st.crane_id);
      else if (said_down && !said_taken_over)
        daemon::log(daemon::LogLevel::kNotice, "MQTT broker {}: connected again", where);
      ever_connected = true;
      said_down = false;
      std::lock_guard lock(sh.mutex);
      sh.stats.connected = true;
      ++sh.stats.connections;
    }
    if (up && !stable && Clock::now() - connected_at >= kStable) {
      stable = true;
      short_in_a_row = 0;
      delay = std::chrono::duration<double>(st.retry_initial_s);
      if (said_taken_over) {
        said_taken_over = false;
        daemon::log(daemon::LogLevel::kNotice, "MQTT broker {}: connected again, and the connection holds", where);
      }
    }
    // QoS 0: only onto a connection whose socket has drained.
    uint64_t pose_sent = 0, pose_dropped = 0, units_sent = 0, units_dropped = 0;
    auto send0 = [&](std::deque<std::string>& q, const std::string& t, uint64_t& sent, uint64_t& dropped) {
      for (auto& payload : q) {
        if (up && !mosquitto_want_write(session->mosq) &&
            mosquitto_publish(session->mosq, nullptr, t.c_str(), static_cast<int>(payload.size()), payload.data(), 0,
                              false) == MOSQ_ERR_SUCCESS)
          ++sent;
        else
          ++dropped;
      }
    };
    send0(poses, pose_topic, pose_sent, pose_dropped);
    send0(units, units_topic, units_sent, units_dropped);
    // QoS 1 impacts: those of a lost connection first, then new ones, a
    // window at a time.
    uint64_t impacts_sent = 0;
    if (up) {
      while (session->inflight.size() < kMaxInflight) {
        std::string payload;
        if (!to_resend.empty()) {
          payload = std::move(to_resend.front());
          to_resend.pop_front();
        } else {
          std::lock_guard lock(sh.mutex);
          if (sh.impacts.empty()) break;
          payload = std::move(sh.impacts.front());
          sh.impacts.pop_front();
        }
        int mid = 0;
        if (mosquitto_publish(session->mosq, &mid, impact_topic.c_str(), static_cast<int>(payload.size()),
                              payload.data(), 1, false) != MOSQ_ERR_SUCCESS) {
          to_resend.push_front(std::move(payload));
          break;
        }
        session->inflight.emplace(mid, std::move(payload));
        ++impacts_sent;
      }
    }
    {
      std::lock_guard lock(sh.mutex);
      sh.stats.pose_published += pose_sent;
      sh.stats.pose_dropped += pose_dropped;
      sh.stats.units_published += units_sent;
      sh.stats.units_dropped += units_dropped;
      sh.stats.impacts_published += impacts_sent;
      if (session) {
        sh.stats.impacts_acknowledged += session->acknowledged;
        sh.stats.impacts_pending -= std::min(sh.stats.impacts_pending, session->acknowledged);
        session->acknowledged = 0;
      }
    }
    if (stopping) break;
    if (!session && Clock::now() >= next_attempt) {
      session = std::make_unique<Session>();
      session->started = Clock::now();
      session->mosq = mosquitto_new(st.client_id.c_str(), true, session.get());
      if (!session->mosq) {
        fail("cannot create a libmosquitto client");
        continue;
      }
      configure(session->mosq, st, status_topic);  // checked in the constructor
      mosquitto_connect_callback_set(session->mosq, on_connect);
      mosquitto_disconnect_callback_set(session->mosq, on_disconnect);
      mosquitto_publish_callback_set(session->mosq, on_publish);
      // Blocking TCP connect (mosquitto_loop needs mosquitto_connect): on
      // this thread only; the CONNACK arrives in mosquitto_loop.
      errno = 0;
      const int rc = mosquitto_connect(session->mosq, st.endpoint.host.c_str(), st.endpoint.port, st.keepalive_s);
      const int err = errno;
      if (rc != MOSQ_ERR_SUCCESS) fail(connect_problem(rc, err, st.endpoint.host));
    }
  }
  // A clean stop: "offline" (retained), then what is in flight, within the budget.
  if (session && session->connected) {
    mosquitto_publish(session->mosq, nullptr, status_topic.c_str(), 7, "offline", 1, true);
    const auto end = Clock::now() + kStopBudget;
    while (Clock::now() < end && (!session->inflight.empty() || mosquitto_want_write(session->mosq)))
      if (mosquitto_loop(session->mosq, 10, 1) != MOSQ_ERR_SUCCESS) break;
    mosquitto_disconnect(session->mosq);
    mosquitto_loop(session->mosq, 10, 1);
    std::lock_guard lock(sh.mutex);
    sh.stats.impacts_acknowledged += session->acknowledged;
    sh.stats.impacts_pending -= std::min(sh.stats.impacts_pending, session->acknowledged);
  }
  session.reset();
}

}  // namespace boomsense::live
