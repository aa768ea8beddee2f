// Sparkplug B 3.0 on the MQTT channel (issue 27, docs/mqtt.md): the client is
// an edge node (the crane) with the devices "boom" (pose, impacts) and
// "unit1".."unit6", so a Sparkplug host (Ignition and others) shows the crane
// without configuration. Payloads: sparkplug_payload.hpp.
//
// Session rules (specification chapter 5, "Operational Behavior"):
//   - the will is NDEATH (QoS 1, not retained) with the bdSeq of this
//     connection; bdSeq counts the connections 0, 1, ... 255, 0 (kept across
//     reconnects; a restarted client begins at 0 again);
//   - after CONNACK: subscribe NCMD and DCMD of this edge node, and the
//     primary host's STATE when one is named; NBIRTH (seq 0, the same bdSeq,
//     every node metric) then one DBIRTH per device (every metric's name,
//     datatype, value and engUnit), before any data; with a primary host,
//     only once its STATE says online (and after NDEATH and a new
//     connection when it says offline);
//   - DDATA of the boom at the pose rate, of each unit once a second; every
//     message after NBIRTH takes the next seq (0..255, wrapping); impacts as
//     DDATA of the boom's Impact/* metrics, stamped with the impact's time;
//   - an NCMD "Node Control/Rebirth" = true: NBIRTH and DBIRTHs again;
//   - a clean stop publishes NDEATH itself, then disconnects.
// Like MqttPublisher: its own thread; the client's loop hands it values
// through bounded queues and never waits; pose and units are dropped (and
// counted) while the broker is away; impacts are kept (bounded) and sent
// after the next births. QoS 0 as the specification wants for data: a
// message in a connection that breaks can be lost, and the host sees the gap
// in seq.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "boomsense/live/estimate.hpp"
#include "boomsense/live/mqtt_publisher.hpp"
#include "boomsense/live/sparkplug_payload.hpp"

namespace boomsense::live {

struct SparkplugSettings {
  std::string group;         // the Sparkplug group id (--sparkplug GROUP)
  std::string primary_host;  // the primary host's id (--sparkplug-host), empty: none
};

struct SparkplugStats {
  bool connected = false;
  bool born = false;  // NBIRTH sent on this connection
  uint64_t connections = 0;
  uint64_t bd_seq = 0;  // of the current (or last) connection
  uint64_t births = 0;  // NBIRTHs (with their DBIRTHs)
  uint64_t rebirths = 0;  // of them on a host's request
  uint64_t pose_published = 0, units_published = 0, impacts_published = 0;
  uint64_t pose_dropped = 0, units_dropped = 0, impacts_dropped = 0;
  uint64_t impacts_pending = 0;
};

class SparkplugPublisher {
 public:
  SparkplugPublisher(MqttSettings mqtt, SparkplugSettings sparkplug);
  ~SparkplugPublisher();
  SparkplugPublisher(const SparkplugPublisher&) = delete;
  SparkplugPublisher& operator=(const SparkplugPublisher&) = delete;

  // The latest snapshot: the boom's DDATA now (and the values of the next births).
  void publish_pose(const Snapshot& s);
  // The units' DDATA (once a second).
  void publish_units(const Snapshot& s);
  void publish_impact(const ImpactEstimate& r);

  SparkplugStats stats() const;
  std::string edge_node() const { return mqtt_.crane_id; }

 private:
  struct Shared;
  static void run_thread(Shared& shared);
  MqttSettings mqtt_;
  SparkplugSettings sparkplug_;
  std::shared_ptr<Shared> shared_;
  std::thread thread_;
};

}  // namespace boomsense::live
