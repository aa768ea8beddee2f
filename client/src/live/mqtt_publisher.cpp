#include "boomsense/live/mqtt_publisher.hpp"

#include <mosquitto.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/daemon/log.hpp"
#include "mqtt_common.hpp"

namespace boomsense::live {

namespace {

using detail::Clock;
using detail::lib_init;

constexpr size_t kMaxInflight = 32;  // QoS 1 messages awaiting PUBACK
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

// What the client's thread and the publisher thread share.
struct MqttPublisher::Shared : detail::PublisherShared {
  MqttSettings settings;
  std::string topic_prefix;
  std::deque<std::string> poses, units;  // newest last; bounded by queue_capacity
  std::deque<std::string> impacts;       // not yet handed to the broker; bounded
  MqttStats stats;
};

namespace {

// One connection, and the QoS 1 impacts it has in flight.
struct Session : detail::Connection {
  std::map<int, std::string> inflight;  // mid -> payload, QoS 1 awaiting PUBACK
  uint64_t acknowledged = 0;
};

void on_publish(mosquitto*, void* obj, int mid) {
  auto* s = static_cast<Session*>(static_cast<detail::Connection*>(obj));
  if (s->inflight.erase(mid) > 0) ++s->acknowledged;
}

// A QoS 0 queue keeps the newest `capacity` messages: a broker that is away
// or slow costs the oldest ones (counted), never the caller's time.
void push_newest(std::deque<std::string>& queue, std::string payload, size_t capacity, uint64_t& dropped) {
  if (queue.size() >= capacity) {
    queue.pop_front();
    ++dropped;
  }
  queue.push_back(std::move(payload));
}

// Applies the settings to a new handle; returns the problem, or empty.
std::string configure(mosquitto* mosq, const MqttSettings& st, const std::string& status_topic) {
  return detail::configure(mosq, st, status_topic, "offline", true);
}

}  // namespace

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
    detail::Connection probe;
    probe.mosq = mosquitto_new(settings_.client_id.c_str(), true, &probe);
    if (!probe.mosq) throw std::runtime_error("MQTT: cannot create a libmosquitto client");
    const std::string problem = configure(probe.mosq, settings_, topic("status"));
    if (!problem.empty()) throw std::runtime_error("MQTT: " + problem);
  }
  shared_->settings = settings_;
  shared_->topic_prefix = topic("");
  thread_ = detail::start_publisher_thread(shared_, [](Shared& sh) { run_thread(sh); });
}

MqttPublisher::~MqttPublisher() { detail::stop_publisher_thread(*shared_, thread_, kStopBudget, settings_.endpoint); }

std::string MqttPublisher::topic(std::string_view leaf) const {
  return fmt::format("boomsense/{}/{}", settings_.crane_id, leaf);
}

void MqttPublisher::publish_pose(std::string payload) {
  std::lock_guard lock(shared_->mutex);
  push_newest(shared_->poses, std::move(payload), settings_.queue_capacity, shared_->stats.pose_dropped);
  shared_->wake();
}

void MqttPublisher::publish_units(std::string payload) {
  std::lock_guard lock(shared_->mutex);
  push_newest(shared_->units, std::move(payload), settings_.queue_capacity, shared_->stats.units_dropped);
  shared_->wake();
}

void MqttPublisher::publish_impact(std::string payload) {
  std::lock_guard lock(shared_->mutex);
  auto& st = shared_->stats;
  if (detail::queue_undelivered(shared_->impacts, std::move(payload), settings_.impact_capacity, st.impacts_pending,
                                st.impacts_dropped) &&
      st.impacts_dropped == 1)
    daemon::log(daemon::LogLevel::kWarning, "MQTT: more than {} impacts undelivered: dropping the oldest",
                settings_.impact_capacity);
  shared_->wake();
}

MqttStats MqttPublisher::stats() const { return detail::locked_stats(*shared_); }

void MqttPublisher::run_thread(Shared& sh) {
  const MqttSettings& st = sh.settings;
  const std::string status_topic = sh.topic_prefix + "status", pose_topic = sh.topic_prefix + "pose",
                    units_topic = sh.topic_prefix + "units", impact_topic = sh.topic_prefix + "impact";
  const std::string where = detail::broker_url(st.endpoint);
  std::unique_ptr<Session> session;
  std::deque<std::string> to_resend;  // impacts that were in flight on a lost connection
  detail::Backoff backoff(st);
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
    if (!said_down && !said_taken_over) detail::warn_broker_down(where, reason, "pose messages", st.retry_max_s);
    said_down = true;
    backoff.failed();
    std::lock_guard lock(sh.mutex);
    sh.stats.connected = false;
  };

  while (true) {
    detail::wait_and_service(sh.wake_fd, session.get(), backoff.next_attempt());
    if (session)
      if (const auto problem = session->problem()) fail(*problem);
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
      backoff.reset();
      if (said_taken_over) {
        said_taken_over = false;
        daemon::log(daemon::LogLevel::kNotice, "MQTT broker {}: connected again, and the connection holds", where);
      }
    }
    // QoS 0: only onto a connection whose socket has drained.
    detail::RoundCounts counts;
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
    send0(poses, pose_topic, counts.pose_sent, counts.pose_dropped);
    send0(units, units_topic, counts.units_sent, counts.units_dropped);
    // QoS 1 impacts: those of a lost connection first, then new ones, a
    // window at a time.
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
        ++counts.impacts_sent;
      }
    }
    {
      std::lock_guard lock(sh.mutex);
      counts.add_to(sh.stats);
      if (session) {
        sh.stats.impacts_acknowledged += session->acknowledged;
        sh.stats.impacts_pending -= std::min(sh.stats.impacts_pending, session->acknowledged);
        session->acknowledged = 0;
      }
    }
    if (stopping) break;
    if (!session && backoff.due()) {
      session = std::make_unique<Session>();
      if (!session->create(st)) {
        fail("cannot create a libmosquitto client");
        continue;
      }
      configure(session->mosq, st, status_topic);  // checked in the constructor
      mosquitto_publish_callback_set(session->mosq, on_publish);
      if (const auto problem = session->connect(st)) fail(*problem);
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
