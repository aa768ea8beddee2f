// The client's metrics (issue 15, item 3): what GET /metrics on the page
// server answers, in the Prometheus text format 0.0.4
// (daemon/prometheus.hpp). A MetricsRegistry holds the latest values under a
// mutex: the client's loop sets the per-server part a few times a second,
// and each channel above this library registers its own section (issue 25:
// this library knows none of them); the page server's thread formats the
// exposition per scrape and adds its own connection counts. Nothing here
// blocks for longer than a copy of the sections.
//
// Names: boomsense_client_*, counters end in _total, times in seconds.
// Families without data (no estimator, no MQTT publisher) still get their
// HELP and TYPE lines and zero-valued gauges, so dashboards never see a
// family appear from nowhere.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "boomsense/client/row_ingest.hpp"
#include "boomsense/client/status_board.hpp"
#include "boomsense/daemon/prometheus.hpp"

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

// One part of the exposition that a channel above this library registers
// (the live estimator, the page server, the MQTT publisher: live/channel_metrics.hpp):
// it writes its families. A section holds copies of its values, so that the
// page server's thread can run it while the loop sets the next one.
using MetricsSection = std::function<void(daemon::PrometheusText&)>;

// The client's own families: per server, the recording side.
void format_server_metrics(daemon::PrometheusText& m, const std::vector<ServerMetrics>& servers);

class MetricsRegistry {
 public:
  // The client's loop.
  void set_servers(std::vector<ServerMetrics> servers);
  // A channel's section under `name`: added, or replaced with newer values.
  // Sections are written in the order they were first added.
  void set_section(const std::string& name, MetricsSection section);

  // Any thread (the page server's): the whole exposition (Prometheus text
  // 0.0.4): the servers, every section, then `extra` (the caller's own part,
  // made at the scrape).
  std::string exposition(const MetricsSection& extra = {}) const;

 private:
  mutable std::mutex mutex_;
  std::vector<ServerMetrics> servers_;
  std::vector<std::pair<std::string, MetricsSection>> sections_;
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
