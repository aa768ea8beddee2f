// The client's metrics (issue 15, item 3): what GET /metrics on the page
// server answers, in the Prometheus text format 0.0.4
// (daemon/prometheus.hpp). A MetricsRegistry holds the latest values under a
// mutex: the client's loop sets its parts (per server, per unit, the
// estimator) a few times a second, a publisher thread (MQTT) counts its
// messages into it at any time, and the page server's thread takes a
// snapshot() per scrape and adds its own connection counts. Nothing here
// blocks for longer than a copy of the snapshot.
//
// Names: boomsense_client_*, counters end in _total, times in seconds.
// Families without data (no estimator, no MQTT publisher) still get their
// HELP and TYPE lines and zero-valued gauges, so dashboards never see a
// family appear from nowhere.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "boomsense/client/row_ingest.hpp"
#include "boomsense/client/status_board.hpp"

namespace boomsense::client {

// One server (one UDP port): the recording side, from RowIngest and the
// command channel.
struct ServerMetrics {
  std::string server;  // "IP:PORT" (the UDP port)
  std::string units;   // units seen from it, by the [units] table ("1"; "" unknown; "1,2" several)
  uint64_t datagrams = 0;
  uint64_t frames_recorded = 0;
  StatusBoard::ServerCounts counts;    // lost, duplicates, foreign, malformed, suspect
  std::optional<double> path_delay_s;  // as written in `# path` lines
  bool command_connected = false;
};

// One unit as the online estimator sees it (live/estimate.hpp UnitStatus).
struct UnitMetrics {
  int unit = 0;
  uint32_t serial = 0;
  std::string server;  // "IP:PORT" of the server it arrives from ("" not seen yet)
  bool seen = false;
  uint64_t frames = 0;  // rows the estimator took
  double rate_hz = 0;   // frames in the last second
  double temp_degC = 0;
  double clock_offset_s = 0;         // cabin - device (the device's power-on time on the cabin clock)
  double clock_offset_change_s = 0;  // since the unit's first estimate
  double clock_drift_ppm = 0;        // the device clock against the cabin clock
  double path_delay_s = 0;           // the path's measured minimum delay (0: unknown)
  bool at_rest = false;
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

// The MQTT publisher's part (--mqtt, live/mqtt_publisher.hpp's MqttStats,
// copied by the client's loop): zero without a publisher.
struct MqttMetrics {
  bool enabled = false;
  bool connected = false;
  std::map<std::string, uint64_t, std::less<>> published_by_topic;  // topic leaf: pose, units, impact
  uint64_t dropped = 0;          // pose and units messages dropped, impacts beyond the queue
  uint64_t connects = 0;         // successful (re)connections
  uint64_t impacts_pending = 0;  // impacts not yet acknowledged by the broker
};

struct MetricsSnapshot {
  std::vector<ServerMetrics> servers;
  EstimatorMetrics estimator;
  PageMetrics page;
  MqttMetrics mqtt;
};

// The whole exposition (Prometheus text format 0.0.4).
std::string format_metrics(const MetricsSnapshot& s);

class MetricsRegistry {
 public:
  // The client's loop.
  void set_servers(std::vector<ServerMetrics> servers);
  void set_estimator(EstimatorMetrics estimator);

  void set_mqtt(MqttMetrics mqtt);

  // Any thread (the page server's).
  MetricsSnapshot snapshot() const;

 private:
  mutable std::mutex mutex_;
  MetricsSnapshot latest_;
};

// systemd's STATUS= line for the client (`systemctl status`), at most once
// a second: "1200 frames/s from 2 of 3 server(s); recorded 34567, lost 0, duplicates 0".
class ClientStatusLine {
 public:
  explicit ClientStatusLine(int64_t now_mono_us) : last_us_(now_mono_us) {}
  bool is_due(int64_t now_mono_us) const { return now_mono_us - last_us_ >= 1'000'000; }
  // The line over the time since the last one (call when is_due).
  std::string line(int64_t now_mono_us, const std::vector<ServerStats>& stats,
                   const std::vector<StatusBoard::ServerCounts>& counts);

 private:
  int64_t last_us_;
  std::vector<uint64_t> last_frames_;
};

}  // namespace boomsense::client
