// The client's online side (--calib, --live, --http, --can-log,
// --can-interface): the LiveEstimator fed by the recorded rows, the CAN
// reference from a growing candump file or a SocketCAN interface, snapshots
// published to the page server (publish_hz) and the terminal view (5 Hz),
// and the metrics registry the page server's GET /metrics formats.
// The client's loop calls tick() between turns; nothing here blocks.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/can/frame.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/client/metrics.hpp"
#include "boomsense/daemon/clock.hpp"
#include "boomsense/live/can_follower.hpp"
#include "boomsense/live/http_server.hpp"
#include "boomsense/live/live_estimator.hpp"
#include "boomsense/live/mqtt_publisher.hpp"
#include "boomsense/live/pose_can_output.hpp"
#include "boomsense/live/rate_schedule.hpp"
#include "boomsense/live/sparkplug_publisher.hpp"
#include "boomsense/live/terminal_view.hpp"

namespace boomsense::can {
class SocketCanSource;
}

namespace boomsense::live {

struct LiveOptions {
  std::filesystem::path config;   // crane TOML: [units], geometry, [can.reference]
  std::filesystem::path calib;    // calibration directory
  std::filesystem::path can_log;  // follow this growing candump -l file (empty: none)
  std::string can_interface;      // or read this SocketCAN interface (empty: none)
  int http_port = -1;             // < 0: no page; 0: any free port
  std::string http_bind = "127.0.0.1";
  double publish_hz = 20.0;  // page updates per second [Hz]
  int terminal_fd = -1;      // >= 0: the --live terminal view on this descriptor
  // MQTT telemetry (--mqtt): no broker when endpoint.host is empty.
  MqttSettings mqtt;
  double mqtt_pose_hz = 20.0;
  // Sparkplug B instead of the JSON topics (--sparkplug GROUP, or
  // [telemetry] sparkplug_group): no group, the JSON topics.
  SparkplugSettings sparkplug;
  // The pose on the CAN bus (--can-out-log FILE or --can-out-interface IFACE).
  std::filesystem::path can_out_log;
  std::string can_out_interface;
  double can_out_hz = 100.0;
};

class LiveSide {
 public:
  // Throws std::runtime_error naming what cannot be opened (calibration
  // files, the CAN log, the SocketCAN interface, the HTTP port).
  LiveSide(const LiveOptions& options, const daemon::Clock& clock);
  ~LiveSide();
  LiveSide(const LiveSide&) = delete;
  LiveSide& operator=(const LiveSide&) = delete;

  LiveEstimator& estimator() { return estimator_; }
  // The MQTT publisher, if --mqtt was given (its statistics).
  const MqttPublisher* mqtt() const { return mqtt_.get(); }
  const SparkplugPublisher* sparkplug() const { return sparkplug_.get(); }
  const PoseCanOutput* can_output() const { return can_out_ ? &*can_out_ : nullptr; }
  // The page server's port (bound), if there is one.
  std::optional<uint16_t> http_port() const;

  // The metrics GET /metrics answers; a publisher (MQTT) counts into it.
  client::MetricsRegistry& metrics() { return metrics_; }

  // Between loop turns: reads what the CAN sources have, and, when due,
  // publishes a snapshot and the metrics; `servers` gives the per-server
  // part (Client::server_metrics()), asked only when a publication is due.
  using ServerMetricsSource = std::function<std::vector<client::ServerMetrics>()>;
  void tick(const ServerMetricsSource& servers);
  // Latency and page statistics as log lines, at the end.
  void report() const;
  // The start failed after this was made: removes the files it created and
  // wrote nothing to (the CAN output's).
  void abandon_outputs();

 private:
  void read_can();
  void say_counter_restarts();
  void update_metrics(const Snapshot& snap, const std::vector<client::ServerMetrics>& servers);

  const daemon::Clock& clock_;
  LiveEstimator estimator_;
  std::array<uint64_t, pipeline::kUnits + 1> restarts_said_{};  // counter restarts already logged, by unit
  client::MetricsRegistry metrics_;
  std::optional<TerminalView> view_;
  std::string http_bind_;
  std::optional<HttpServer> http_;
  int can_fd_ = -1;
  std::filesystem::path can_log_;
  bool said_can_bad_line_ = false;
  bool said_no_reference_ = false;
  bool said_can_read_error_ = false;
  std::unique_ptr<can::SocketCanSource> socketcan_;
  can::ReferenceDecoder decoder_;
  std::vector<can::CanFrame> to_send_;
  CandumpFollower follower_;
  std::vector<crane::JointReference> refs_;
  std::unique_ptr<MqttPublisher> mqtt_;
  std::unique_ptr<SparkplugPublisher> sparkplug_;
  RateSchedule mqtt_schedule_{50'000};
  int64_t next_units_us_ = 0;
  std::optional<SegmentSensors> segments_;  // before can_out_, whose reader uses it
  std::optional<PoseCanOutput> can_out_;
  RateSchedule publish_schedule_{50'000};
  int64_t next_view_us_ = 0;
};

}  // namespace boomsense::live
