// MQTT telemetry (issue 15, docs/mqtt.md): the client's pose, impacts and
// unit status to a broker, through libmosquitto.
//
// The publisher owns its thread and the mosquitto handle; the client's loop
// only hands it finished payloads through a bounded queue (never blocks,
// never waits for the network). Delivery rules:
//   - pose and units (QoS 0): dropped, and counted, while the broker is away
//     or the socket still holds unsent data: stale poses are worthless;
//   - impacts (QoS 1): kept until the broker acknowledged them (PUBACK), at
//     most `impact_capacity` (the oldest beyond that is dropped and said);
//     sent again after a reconnection (at least once: `id` tells repeats);
//   - status: retained "online" on every connection, "offline" as the last
//     will and on a clean stop.
// A broker down at start or lost later is said once on stderr; reconnection
// is retried with exponential back-off (retry_initial_s doubling up to
// retry_max_s); its return is said too.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

namespace boomsense::live {

struct MqttEndpoint {
  std::string host;
  int port = 1883;
  bool tls = false;
};
// mqtt://HOST[:PORT] (default 1883) or mqtts://HOST[:PORT] (TLS, default
// 8883). Returns nullopt and sets `why` on anything else.
std::optional<MqttEndpoint> parse_mqtt_url(std::string_view url, std::string* why);

struct MqttSettings {
  MqttEndpoint endpoint;
  std::string crane_id;  // topic prefix boomsense/<crane_id>/
  std::string client_id;  // empty: "boomsense-<crane_id>"
  // TLS (libmosquitto's mosquitto_tls_set): a CA file or directory to trust,
  // and optionally a client certificate and key.
  std::string ca_file, ca_path, cert_file, key_file;
  bool tls_insecure = false;  // do not check the broker's host name (test brokers only)
  std::string username, password;
  int keepalive_s = 10;
  size_t queue_capacity = 512;    // payloads between the client's loop and the publisher thread
  size_t impact_capacity = 1000;  // undelivered impacts kept
  double retry_initial_s = 0.5;
  double retry_max_s = 30.0;
};

struct MqttStats {
  bool connected = false;
  uint64_t connections = 0;  // successful connections so far
  uint64_t pose_published = 0, units_published = 0, impacts_published = 0;
  uint64_t impacts_acknowledged = 0;
  uint64_t pose_dropped = 0, units_dropped = 0;  // broker away, socket busy or queue full
  uint64_t impacts_dropped = 0;                  // beyond impact_capacity
  uint64_t impacts_pending = 0;                  // not yet acknowledged
};

class MqttPublisher {
 public:
  // Starts the thread; never fails because the broker is absent. Throws
  // std::runtime_error on settings libmosquitto refuses (e.g. an unreadable
  // CA file), naming the option.
  explicit MqttPublisher(MqttSettings settings);
  // Publishes "offline" (retained), delivers what it can within ~0.5 s,
  // disconnects and joins the thread.
  ~MqttPublisher();
  MqttPublisher(const MqttPublisher&) = delete;
  MqttPublisher& operator=(const MqttPublisher&) = delete;

  void publish_pose(std::string payload);
  void publish_units(std::string payload);
  void publish_impact(std::string payload);

  MqttStats stats() const;
  std::string topic(std::string_view leaf) const;

 private:
  struct Shared;
  static void run_thread(Shared& shared);
  MqttSettings settings_;
  std::shared_ptr<Shared> shared_;  // also held by the thread (see the destructor)
  std::thread thread_;
};

}  // namespace boomsense::live
