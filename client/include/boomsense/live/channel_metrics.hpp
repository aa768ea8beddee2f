// The live channels' parts of GET /metrics (issue 15, item 3; registered
// with client::MetricsRegistry as sections by LiveSide, issue 25): the
// online estimator's, the page server's and the MQTT publisher's families.
// Names: boomsense_client_*, counters end in _total, times in seconds.
// Every family is written even without data (no estimator output yet, no
// MQTT publisher): zero-valued, so dashboards never see a family appear
// from nowhere.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "boomsense/daemon/prometheus.hpp"
#include "boomsense/live/estimate.hpp"

namespace boomsense::live {

// One unit as the online estimator sees it (estimate.hpp UnitStatus, with
// its server's address).
struct UnitMetrics {
  UnitStatus status;   // the output contract's, as the estimate said it
  std::string server;  // "IP:PORT" of the server it arrives from ("" not seen yet)
};

// A histogram as the exposition format wants it: cumulative counts of the
// observations at or below each bound (ascending, seconds).
struct HistogramMetrics {
  std::vector<double> upper_bounds_s;
  std::vector<uint64_t> cumulative;
  double sum_s = 0;
  uint64_t count = 0;
};

struct EstimatorMetrics {
  bool running = false;  // --calib: the online estimator runs
  std::vector<UnitMetrics> units;
  HistogramMetrics frame_to_angle;  // kernel receive stamp -> joint angle published
  uint64_t rows = 0, angle_outputs = 0, impacts_detected = 0, reference_samples = 0, unknown_serial = 0;
};

// Filled by the page server at each scrape.
struct PageMetrics {
  uint64_t clients_connected = 0;  // open connections now
  uint64_t event_streams = 0;      // of which /events streams
  uint64_t connections_total = 0;
  uint64_t events_sent = 0, events_dropped = 0, timed_out = 0;
};

// The MQTT publisher's part (mqtt_publisher.hpp's MqttStats, copied by the
// client's loop): zero without a publisher.
struct MqttMetrics {
  bool enabled = false;
  bool connected = false;
  std::map<std::string, uint64_t, std::less<>> published_by_topic;  // full topic: .../pose, .../units, .../impact
  uint64_t dropped = 0;          // pose and units messages dropped, impacts beyond the queue
  uint64_t connects = 0;         // successful (re)connections
  uint64_t impacts_pending = 0;  // impacts not yet acknowledged by the broker
};

void write_estimator_metrics(daemon::PrometheusText& m, const EstimatorMetrics& e);
void write_page_metrics(daemon::PrometheusText& m, const PageMetrics& p);
void write_mqtt_metrics(daemon::PrometheusText& m, const MqttMetrics& q);

}  // namespace boomsense::live
