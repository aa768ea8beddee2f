#include "boomsense/live/sparkplug_publisher.hpp"

#include <mosquitto.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/daemon/log.hpp"
#include "mqtt_common.hpp"

namespace boomsense::live {

namespace sp = sparkplug;

namespace {

using detail::Clock;
constexpr auto kStopBudget = std::chrono::milliseconds(500);
constexpr const char* kDevices[] = {"unit1", "unit2", "unit3", "unit4", "unit5", "unit6"};

uint64_t now_ms() {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

}  // namespace

struct SparkplugPublisher::Shared : detail::PublisherShared {
  MqttSettings mqtt;
  SparkplugSettings sp;
  // Handed over by the client's loop (newest only for pose and units).
  std::optional<std::vector<sp::Metric>> pose;
  std::optional<std::vector<std::vector<sp::Metric>>> units;
  std::deque<ImpactEstimate> impacts;
  // The values the next births declare.
  std::vector<sp::Metric> last_pose = sp::boom_pose_metrics(Snapshot{});
  std::vector<std::vector<sp::Metric>> last_units;
  std::optional<ImpactEstimate> last_impact;
  SparkplugStats stats;
};

namespace {

// One connection, its bdSeq and what the host and commands said on it.
struct Session : detail::Connection {
  uint64_t bd_seq = 0;
  // From the message callback.
  std::string ncmd_topic, state_topic;
  bool rebirth_asked = false;
  std::optional<bool> host_online;  // nullopt: not heard yet
  uint64_t host_timestamp_ms = 0;
  bool bad_command_said = false;
};

void on_message(mosquitto*, void* obj, const mosquitto_message* m) {
  auto* s = static_cast<Session*>(static_cast<detail::Connection*>(obj));
  if (m == nullptr || m->topic == nullptr) return;
  const std::string_view payload(static_cast<const char*>(m->payload), static_cast<size_t>(std::max(0, m->payloadlen)));
  if (s->ncmd_topic == m->topic) {
    std::string why;
    const auto cmd = sp::decode(payload, &why);
    if (!cmd) {
      if (!s->bad_command_said)
        daemon::log(daemon::LogLevel::kWarning, "Sparkplug: an NCMD that is {}: ignored", why);
      s->bad_command_said = true;
      return;
    }
    if (sp::asks_rebirth(*cmd)) s->rebirth_asked = true;
  } else if (!s->state_topic.empty() && s->state_topic == m->topic) {
    const auto state = sp::parse_state(payload);
    // 3.0: a STATE older than the one last heard is stale, ignored.
    if (!state || state->timestamp_ms < s->host_timestamp_ms) return;
    s->host_timestamp_ms = state->timestamp_ms;
    s->host_online = state->online;
  }
}

}  // namespace

SparkplugPublisher::SparkplugPublisher(MqttSettings mqtt, SparkplugSettings sparkplug)
    : mqtt_(std::move(mqtt)), sparkplug_(std::move(sparkplug)), shared_(std::make_shared<Shared>()) {
  detail::lib_init();
  for (const auto& [what, id] :
       {std::pair{"group", &sparkplug_.group}, std::pair{"edge node (crane id)", &mqtt_.crane_id}}) {
    const std::string problem = sp::id_problem(*id);
    if (!problem.empty()) throw std::runtime_error(fmt::format("Sparkplug {} '{}' {}", what, *id, problem));
  }
  if (!sparkplug_.primary_host.empty() && !sp::id_problem(sparkplug_.primary_host).empty())
    throw std::runtime_error(fmt::format("Sparkplug primary host '{}' {}", sparkplug_.primary_host,
                                         sp::id_problem(sparkplug_.primary_host)));
  if (mqtt_.client_id.empty()) mqtt_.client_id = "boomsense-" + mqtt_.crane_id;
  {
    mosquitto* probe = mosquitto_new(mqtt_.client_id.c_str(), true, nullptr);
    if (probe == nullptr) throw std::runtime_error("MQTT: cannot create a libmosquitto client");
    const std::string problem = detail::configure(probe, mqtt_, "spBv1.0/probe", "x", false);
    mosquitto_destroy(probe);
    if (!problem.empty()) throw std::runtime_error("MQTT: " + problem);
  }
  shared_->mqtt = mqtt_;
  shared_->sp = sparkplug_;
  for (int u = 1; u <= 6; ++u) {
    UnitStatus v;
    v.unit = u;
    shared_->last_units.push_back(sp::unit_metrics(v));
  }
  thread_ = detail::start_publisher_thread(shared_, [](Shared& sh) { run_thread(sh); });
}

SparkplugPublisher::~SparkplugPublisher() {
  detail::stop_publisher_thread(*shared_, thread_, kStopBudget, mqtt_.endpoint);
}

void SparkplugPublisher::publish_pose(const Snapshot& s) {
  std::vector<sp::Metric> m = sp::boom_pose_metrics(s);
  std::lock_guard lock(shared_->mutex);
  if (shared_->pose) ++shared_->stats.pose_dropped;  // the thread did not take the last one
  shared_->pose = std::move(m);
  shared_->wake();
}

void SparkplugPublisher::publish_units(const Snapshot& s) {
  std::vector<std::vector<sp::Metric>> all;
  for (int u = 1; u <= 6; ++u) {
    UnitStatus v;
    v.unit = u;
    for (const UnitStatus& x : s.units)
      if (x.unit == u) v = x;
    all.push_back(sp::unit_metrics(v));
  }
  std::lock_guard lock(shared_->mutex);
  if (shared_->units) ++shared_->stats.units_dropped;
  shared_->units = std::move(all);
  shared_->wake();
}

void SparkplugPublisher::publish_impact(const ImpactEstimate& r) {
  std::lock_guard lock(shared_->mutex);
  detail::queue_undelivered(shared_->impacts, r, shared_->mqtt.impact_capacity, shared_->stats.impacts_pending,
                            shared_->stats.impacts_dropped);
  shared_->wake();
}

SparkplugStats SparkplugPublisher::stats() const { return detail::locked_stats(*shared_); }

void SparkplugPublisher::run_thread(Shared& sh) {
  const MqttSettings& st = sh.mqtt;
  const std::string& group = sh.sp.group;
  const std::string& edge = st.crane_id;
  const std::string nbirth = sp::topic(group, "NBIRTH", edge), ndeath = sp::topic(group, "NDEATH", edge),
                    ncmd = sp::topic(group, "NCMD", edge), dcmd = sp::topic(group, "DCMD", edge) + "/#";
  const std::string boom_birth = sp::topic(group, "DBIRTH", edge, "boom"),
                    boom_data = sp::topic(group, "DDATA", edge, "boom");
  const std::string where = detail::broker_url(st.endpoint);
  std::unique_ptr<Session> session;
  uint64_t next_bd_seq = 0;
  uint64_t seq = 0;
  bool born = false;
  bool announced = false;
  bool said_down = false, ever_connected = false, said_waiting = false;
  detail::Backoff backoff(st);

  auto fail = [&](const std::string& reason) {
    session.reset();
    announced = false;
    born = false;
    if (!said_down) detail::warn_broker_down(where, reason, "Sparkplug pose messages", st.retry_max_s);
    said_down = true;
    backoff.failed();
    std::lock_guard lock(sh.mutex);
    sh.stats.connected = false;
    sh.stats.born = false;
  };
  // QoS 0, not retained (Sparkplug's data and births); a payload whose
  // publish failed consumes no seq.
  auto publish = [&](const std::string& topic, const std::string& payload) {
    return mosquitto_publish(session->mosq, nullptr, topic.c_str(), static_cast<int>(payload.size()), payload.data(), 0,
                             false) == MOSQ_ERR_SUCCESS;
  };
  auto next_seq = [&] {
    seq = (seq + 1) % 256;
    return seq;
  };
  auto births = [&](bool requested) {
    std::vector<sp::Metric> pose;
    std::vector<std::vector<sp::Metric>> units;
    std::optional<ImpactEstimate> impact;
    {
      std::lock_guard lock(sh.mutex);
      pose = sh.last_pose;
      units = sh.last_units;
      impact = sh.last_impact;
    }
    const uint64_t t = now_ms();
    seq = 0;
    publish(nbirth, sp::encode(t, 0, sp::node_birth_metrics(session->bd_seq, edge), true));
    std::vector<sp::Metric> boom = pose;
    for (auto& m : sp::boom_impact_metrics(impact ? &*impact : nullptr)) boom.push_back(std::move(m));
    publish(boom_birth, sp::encode(t, next_seq(), boom, true));
    for (size_t u = 0; u < units.size() && u < 6; ++u)
      publish(sp::topic(group, "DBIRTH", edge, kDevices[u]), sp::encode(t, next_seq(), units[u], true));
    born = true;
    std::lock_guard lock(sh.mutex);
    sh.stats.born = true;
    ++sh.stats.births;
    if (requested) ++sh.stats.rebirths;
  };

  while (true) {
    detail::wait_and_service(sh.wake_fd, session.get(), backoff.next_attempt());
    if (session)
      if (const auto problem = session->problem()) fail(*problem);
    const bool up = session && session->connected;
    if (up && !announced) {
      announced = true;
      mosquitto_subscribe(session->mosq, nullptr, ncmd.c_str(), 1);
      mosquitto_subscribe(session->mosq, nullptr, dcmd.c_str(), 1);
      if (!sh.sp.primary_host.empty())
        mosquitto_subscribe(session->mosq, nullptr, session->state_topic.c_str(), 1);
      else
        session->host_online = true;
      if (!ever_connected)
        daemon::log(daemon::LogLevel::kNotice, "MQTT: Sparkplug B edge node spBv1.0/{}/.../{} on {} (bdSeq {})",
                    group, edge, where, session->bd_seq);
      else if (said_down)
        daemon::log(daemon::LogLevel::kNotice, "MQTT broker {}: connected again (bdSeq {})", where, session->bd_seq);
      ever_connected = true;
      said_down = false;
      std::lock_guard lock(sh.mutex);
      sh.stats.connected = true;
      ++sh.stats.connections;
      sh.stats.bd_seq = session->bd_seq;
    }
    if (up && born && session->host_online == false) {
      // The primary host went offline: death, then a new connection that
      // waits for it (specification 5.x, primary host application).
      daemon::log(daemon::LogLevel::kWarning,
                  "Sparkplug: primary host '{}' is offline: NDEATH sent, reconnecting to wait for it",
                  sh.sp.primary_host);
      publish(ndeath, sp::encode(now_ms(), std::nullopt, sp::ndeath_metrics(session->bd_seq), false));
      mosquitto_loop_write(session->mosq, 1);
      mosquitto_disconnect(session->mosq);
      said_down = true;  // its return is said
      fail("primary host offline");
      backoff.reset();
      continue;
    }
    if (up && !born && session->host_online == true) {
      births(false);
      said_waiting = false;
    } else if (up && !born && !said_waiting && session->host_online == false) {
      daemon::log(daemon::LogLevel::kNotice, "Sparkplug: waiting for primary host '{}' to be online before NBIRTH",
                  sh.sp.primary_host);
      said_waiting = true;
    }
    if (up && born && session->rebirth_asked) {
      session->rebirth_asked = false;
      births(true);
    }
    std::optional<std::vector<sp::Metric>> pose;
    std::optional<std::vector<std::vector<sp::Metric>>> units;
    std::deque<ImpactEstimate> impacts;
    bool stopping = false;
    {
      std::lock_guard lock(sh.mutex);
      pose.swap(sh.pose);
      units.swap(sh.units);
      if (pose) sh.last_pose = *pose;
      if (units) sh.last_units = *units;
      if (up && born) impacts.swap(sh.impacts);
      stopping = sh.stopping;
    }
    detail::RoundCounts counts;
    const bool can_send = up && born && !mosquitto_want_write(session->mosq);
    const uint64_t t = now_ms();
    if (pose) {
      if (can_send && publish(boom_data, sp::encode(t, (seq + 1) % 256, *pose, false))) {
        next_seq();
        ++counts.pose_sent;
      } else {
        ++counts.pose_dropped;
      }
    }
    if (units) {
      for (size_t u = 0; u < units->size() && u < 6; ++u) {
        if (can_send &&
            publish(sp::topic(group, "DDATA", edge, kDevices[u]), sp::encode(t, (seq + 1) % 256, (*units)[u], false))) {
          next_seq();
          ++counts.units_sent;
        } else {
          ++counts.units_dropped;
        }
      }
    }
    std::optional<ImpactEstimate> last_impact;
    for (const ImpactEstimate& r : impacts) {
      // Births have been sent on this connection: the host knows the metrics.
      publish(boom_data, sp::encode(t, next_seq(), sp::boom_impact_metrics(&r), false));
      ++counts.impacts_sent;
      last_impact = r;
    }
    {
      std::lock_guard lock(sh.mutex);
      counts.add_to(sh.stats);
      sh.stats.impacts_pending -= std::min(sh.stats.impacts_pending, counts.impacts_sent);
      if (last_impact) sh.last_impact = last_impact;
    }
    if (stopping) break;
    if (!session && backoff.due()) {
      session = std::make_unique<Session>();
      session->bd_seq = next_bd_seq;
      next_bd_seq = (next_bd_seq + 1) % 256;
      session->ncmd_topic = ncmd;
      if (!sh.sp.primary_host.empty()) session->state_topic = sp::state_topic(sh.sp.primary_host);
      if (!session->create(st)) {
        fail("cannot create a libmosquitto client");
        continue;
      }
      // The will: this connection's NDEATH (QoS 1, not retained).
      detail::configure(session->mosq, st, ndeath,
                        sp::encode(now_ms(), std::nullopt, sp::ndeath_metrics(session->bd_seq), false), false);
      mosquitto_message_callback_set(session->mosq, on_message);
      if (const auto problem = session->connect(st)) fail(*problem);
    }
  }
  // A clean stop: NDEATH ourselves (the broker sends no will on DISCONNECT).
  if (session && session->connected) {
    publish(ndeath, sp::encode(now_ms(), std::nullopt, sp::ndeath_metrics(session->bd_seq), false));
    const auto end = Clock::now() + kStopBudget;
    while (Clock::now() < end && mosquitto_want_write(session->mosq))
      if (mosquitto_loop(session->mosq, 10, 1) != MOSQ_ERR_SUCCESS) break;
    mosquitto_disconnect(session->mosq);
    mosquitto_loop(session->mosq, 10, 1);
  }
  session.reset();
}

}  // namespace boomsense::live
