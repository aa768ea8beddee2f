#include "boomsense/live/live_side.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/can/filter.hpp"
#include "boomsense/can/socketcan.hpp"
#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/net.hpp"
#include "boomsense/live/channel_metrics.hpp"
#include "boomsense/live/page.hpp"
#include "boomsense/live/page_payload.hpp"
#include "boomsense/live/telemetry.hpp"
#include "boomsense/live/terminal_text.hpp"

namespace boomsense::live {

LiveSide::LiveSide(const LiveOptions& o, const daemon::Clock& clock)
    : clock_(clock),
      estimator_(calibration_files::load_pipeline_inputs(o.config, o.calib), clock),
      decoder_(can::load_reference_layout(o.config)),
      follower_(decoder_.layout()) {
  if (!o.can_log.empty()) {
    can_fd_ = ::open(o.can_log.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (can_fd_ < 0)
      throw std::runtime_error(fmt::format("--can-log {}: {}", o.can_log.string(), std::strerror(errno)));
  }
  if (!o.can_interface.empty()) {
    // Kernel filters for the reference and its transport frames. Fails at
    // start where the kernel has no CAN.
    socketcan_ = std::make_unique<can::SocketCanSource>(o.can_interface, can::reference_filters(decoder_.layout()));
    daemon::log(daemon::LogLevel::kNotice, "CAN reference from {}", socketcan_->describe());
  }
  // The channels' sections, zero until the first publication (every family
  // is there from the first scrape: before the page server starts; MQTT's zero without a publisher).
  metrics_.set_section("estimator", [](daemon::PrometheusText& m) { write_estimator_metrics(m, EstimatorMetrics{}); });
  metrics_.set_section("mqtt", [](daemon::PrometheusText& m) { write_mqtt_metrics(m, MqttMetrics{}); });
  if (o.http_port >= 0) {
    const auto bind = daemon::parse_ipv4(o.http_bind);
    if (!bind) throw std::runtime_error(fmt::format("--http-bind '{}' is not an IPv4 address", o.http_bind));
    http_.emplace(*bind, static_cast<uint16_t>(o.http_port), page_html(), HttpServer::kIdleTimeout_ms,
                  [this](const HttpStats& st) {  // on the page server's thread
                    PageMetrics p;
                    p.clients_connected = st.open_connections;
                    p.event_streams = st.event_streams;
                    p.connections_total = st.connections;
                    p.events_sent = st.events_sent;
                    p.events_dropped = st.events_dropped;
                    p.timed_out = st.timed_out;
                    return metrics_.exposition([p](daemon::PrometheusText& m) { write_page_metrics(m, p); });
                  });
    http_bind_ = o.http_bind;
    daemon::log(daemon::LogLevel::kNotice, "live page on http://{}:{}/", o.http_bind, http_->port());
  }
  publish_schedule_ = RateSchedule(static_cast<int64_t>(1e6 / o.publish_hz));
  std::optional<can::PoseOutputConfig> can_out_config;
  if (!o.can_out_log.empty() || !o.can_out_interface.empty())
    can_out_config = can::load_pose_output(o.config, decoder_.layout());
  if (!o.mqtt.endpoint.host.empty()) {
    mqtt_schedule_ = RateSchedule(static_cast<int64_t>(1e6 / o.mqtt_pose_hz));
    estimator_.keep_impact_records(o.mqtt.impact_capacity);
    if (o.sparkplug.group.empty())
      mqtt_ = std::make_unique<MqttPublisher>(o.mqtt);
    else
      sparkplug_ = std::make_unique<SparkplugPublisher>(o.mqtt, o.sparkplug);
  }
  // The CAN output's file last: everything that can refuse the start has
  // (a start that fails leaves nothing behind; the client abandons it too
  // when a later step fails).
  if (can_out_config) {
    std::unique_ptr<CanFrameSink> sink;
    if (!o.can_out_log.empty())
      sink = std::make_unique<CandumpStreamSink>(o.can_out_log, "can0");
    else
      sink = std::make_unique<SocketCanSink>(o.can_out_interface);
    const can::PoseOutputConfig& out = *can_out_config;
    SensorReader reader;
    if (!out.sensors.empty()) {
      // The standard messages: every boom unit as a slope sensor (issue 27).
      estimator_.keep_unit_motion();
      segments_.emplace(estimator_.pipeline().kinematics(), out.sensors);
      reader = [this](double now_s) {
        std::array<UnitMotion, 7> motion{};
        for (const auto& s : segments_->sensors())
          motion[static_cast<size_t>(s.unit)] = estimator_.take_unit_motion(s.unit);
        return segments_->read(now_s, estimator_.estimate_at(std::llround(now_s * 1e6)), motion);
      };
    }
    can_out_.emplace(out, o.can_out_hz, std::move(sink), 0.2, std::move(reader));
    if (out.proprietary)
      daemon::log(daemon::LogLevel::kNotice,
                  "CAN output: pose as identifier 0x{:08X} (PGN 0x{:04X}, source 0x{:02X}) at {:g} Hz to {}",
                  out.layout.identifier(), out.layout.pgn, out.layout.source, o.can_out_hz, can_out_->describe());
    for (const auto& s : out.sensors)
      daemon::log(daemon::LogLevel::kNotice,
                  "CAN output: unit {} as a slope sensor (SSI2 PGN 61481, ARI 61482, ACCS 61485) from source 0x{:02X} "
                  "at {:g} Hz to {}",
                  s.unit, s.source, o.can_out_hz, can_out_->describe());
  }
  if (o.terminal_fd >= 0) view_.emplace(o.terminal_fd);
  can_log_ = o.can_log;
}

void LiveSide::abandon_outputs() {
  if (can_out_) can_out_->abandon();
}

LiveSide::~LiveSide() {
  if (can_fd_ >= 0) ::close(can_fd_);
}

std::optional<uint16_t> LiveSide::http_port() const {
  if (!http_) return std::nullopt;
  return http_->port();
}

void LiveSide::tick(const ServerMetricsSource& server_metrics) {
  read_can();
  const int64_t now_us = clock_.monotonic_us();
  say_counter_restarts();
  if (can_out_) {
    const int64_t now_rt_us = clock_.realtime_us();
    can_out_->tick(now_rt_us, estimator_.estimate_at(now_rt_us));
  }
  if (mqtt_) {
    for (const ImpactEstimate& i : estimator_.take_impact_records()) mqtt_->publish_impact(impact_payload(i));
  }
  if (sparkplug_) {
    for (const ImpactEstimate& i : estimator_.take_impact_records()) sparkplug_->publish_impact(i);
  }
  const bool page_due = publish_schedule_.due(now_us);
  const bool mqtt_due = (mqtt_ || sparkplug_) && mqtt_schedule_.due(now_us);
  if (!page_due && !mqtt_due) return;
  const std::vector<client::ServerMetrics> servers = server_metrics();
  std::vector<uint64_t> lost_by_server;
  for (const auto& s : servers) lost_by_server.push_back(s.counts.lost);
  estimator_.set_losses(std::move(lost_by_server));
  const Snapshot snap = estimator_.snapshot();
  if (mqtt_due) {
    mqtt_schedule_.advance(now_us);
    if (mqtt_) {
      std::string pose = pose_payload(snap);
      if (!pose.empty()) mqtt_->publish_pose(std::move(pose));
    } else if (snap.estimate.valid) {
      sparkplug_->publish_pose(snap);
    }
    if (now_us >= next_units_us_) {
      next_units_us_ = now_us + 1'000'000;
      if (mqtt_)
        mqtt_->publish_units(units_payload(snap));
      else
        sparkplug_->publish_units(snap);
    }
  }
  if (!page_due) return;
  // At equal rates the page and MQTT fall due in the same turn and share
  // one snapshot.
  publish_schedule_.advance(now_us);
  update_metrics(snap, servers);
  if (http_) http_->publish(page_payload(snap));
  if (view_ && now_us >= next_view_us_) {
    next_view_us_ = now_us + 200'000;
    std::vector<std::string> lines = render_terminal(snap);
    if (http_)
      lines.push_back(fmt::format("page: http://{}:{}/  ({} browser connection(s) so far)", http_bind_, http_->port(),
                                  http_->stats().connections));
    lines.emplace_back("type 'quit' or press Ctrl-C to stop");
    view_->show(lines);
  }
}

void LiveSide::say_counter_restarts() {
  for (int unit = 1; unit <= pipeline::kUnits; ++unit) {
    const pipeline::UnitState st = estimator_.pipeline().unit(unit);
    uint64_t& said = restarts_said_[static_cast<size_t>(unit)];
    if (st.counter_restarts == said) continue;
    // Said when the count moves (restarts between two turns: one line with the
    // count): the operator sees why the unit's clock offset moved.
    said = st.counter_restarts;
    daemon::log(daemon::LogLevel::kWarning,
                "unit {} (serial {}): device counter restarted (power cycle?); clock alignment re-locking, restart {}",
                unit, st.serial, said);
  }
}

void LiveSide::report() const {
  const auto& h = estimator_.latency();
  const auto& p = estimator_.processing_latency();
  daemon::log(daemon::LogLevel::kNotice,
              "estimator: {} joint-angle outputs, latency frame->angle p50 {:.3f} ms p99 {:.3f} ms max {:.3f} ms; "
              "from the estimator's input p50 {:.3f} ms p99 {:.3f} ms max {:.3f} ms",
              h.count(), h.quantile_us(0.5) * 1e-3, h.quantile_us(0.99) * 1e-3, h.max_us() * 1e-3,
              p.quantile_us(0.5) * 1e-3, p.quantile_us(0.99) * 1e-3, p.max_us() * 1e-3);
  if (can_out_) {
    const auto& st = can_out_->stats();
    daemon::log(daemon::LogLevel::kNotice,
                "CAN output: {} pose messages sent, {} dropped (the sink could not take them), {} send errors, {} "
                "periods without a fresh estimate{}; {} standard frames (SSI2, ARI, ACCS) sent, {} requests for "
                "address claimed answered",
                st.sent, st.dropped, st.send_errors, st.skipped_no_estimate,
                st.silenced ? ", silenced by an address claim" : "", st.standard_sent, st.requests_answered);
  }
  if (can_fd_ >= 0 || socketcan_) {
    const can::ReferenceStats& r = can_fd_ >= 0 ? follower_.stats() : decoder_.stats();
    daemon::log(daemon::LogLevel::kNotice, "CAN reference: {} frames, {} reference messages, {} other, {} bad lines",
                r.frames, r.matched, r.ignored, can_fd_ >= 0 ? follower_.bad_lines() : 0);
  }
  if (mqtt_) {
    const MqttStats st = mqtt_->stats();
    daemon::log(daemon::LogLevel::kNotice,
                "MQTT: {} connection(s); pose {} published, {} dropped; units {} published; impacts {} acknowledged, "
                "{} pending, {} dropped",
                st.connections, st.pose_published, st.pose_dropped, st.units_published, st.impacts_acknowledged,
                st.impacts_pending, st.impacts_dropped);
  }
  if (sparkplug_) {
    const SparkplugStats st = sparkplug_->stats();
    daemon::log(daemon::LogLevel::kNotice,
                "MQTT (Sparkplug B): {} connection(s), last bdSeq {}; {} births ({} on request); pose {} published, {} "
                "dropped; units {} published; impacts {} published, {} pending, {} dropped",
                st.connections, st.bd_seq, st.births, st.rebirths, st.pose_published, st.pose_dropped,
                st.units_published, st.impacts_published, st.impacts_pending, st.impacts_dropped);
  }
  if (http_) {
    const auto st = http_->stats();
    daemon::log(daemon::LogLevel::kNotice, "page: {} connection(s), {} updates sent, {} dropped for slow browsers",
                st.connections, st.events_sent, st.events_dropped);
  }
}

void LiveSide::update_metrics(const Snapshot& snap, const std::vector<client::ServerMetrics>& servers) {
  EstimatorMetrics e;
  e.running = true;
  for (const UnitStatus& u : snap.units) {
    UnitMetrics m;
    m.status = u;
    if (u.server_index >= 0 && static_cast<size_t>(u.server_index) < servers.size())
      m.server = servers[static_cast<size_t>(u.server_index)].server;
    e.units.push_back(std::move(m));
  }
  // Bounds around the figures of docs/performance.md (p99 0.2 .. 1.4 ms).
  static constexpr int64_t kBounds_us[] = {100, 250, 500, 1'000, 2'500, 5'000, 10'000, 25'000, 50'000, 100'000};
  const LatencyHistogram& h = estimator_.latency();
  for (const int64_t b : kBounds_us) {
    e.frame_to_angle.upper_bounds_s.push_back(static_cast<double>(b) / 1e6);  // 1e-4, not 9.99e-5
    e.frame_to_angle.cumulative.push_back(h.count_below_us(b));
  }
  e.frame_to_angle.sum_s = h.sum_us() * 1e-6;
  e.frame_to_angle.count = h.count();
  e.rows = snap.rows;
  e.angle_outputs = snap.angle_outputs;
  e.impacts_detected = snap.impacts_total;
  e.reference_samples = snap.reference_samples;
  e.unknown_serial = snap.unknown_serial;
  metrics_.set_servers(servers);
  metrics_.set_section("estimator", [e = std::move(e)](daemon::PrometheusText& m) { write_estimator_metrics(m, e); });
  if (mqtt_) {
    const MqttStats st = mqtt_->stats();
    MqttMetrics q;
    q.enabled = true;
    q.connected = st.connected;
    q.connects = st.connections;
    q.published_by_topic = {{mqtt_->topic("pose"), st.pose_published},
                            {mqtt_->topic("units"), st.units_published},
                            {mqtt_->topic("impact"), st.impacts_published}};
    q.dropped = st.pose_dropped + st.units_dropped + st.impacts_dropped;
    q.impacts_pending = st.impacts_pending;
    metrics_.set_section("mqtt", [q = std::move(q)](daemon::PrometheusText& m) { write_mqtt_metrics(m, q); });
  }
}

void LiveSide::read_can() {
  if (socketcan_) {
    can::CanFrame frame;
    try {
      for (int i = 0; i < 64 && socketcan_->read(frame, 0) == can::CanReadStatus::kFrame; ++i) {
        to_send_.clear();
        const auto r = decoder_.push(frame, &to_send_);
        for (const auto& f : to_send_) socketcan_->write(f);  // transport protocol CTS / acks
        if (r) estimator_.push_reference(*r);
      }
    } catch (const std::exception& e) {
      // The interface went down (ENETDOWN): the reference stops, the
      // recording does not; reading is tried again every turn.
      if (!said_can_read_error_)
        daemon::log(daemon::LogLevel::kWarning, "CAN reference: {}; tried again every turn", e.what());
      said_can_read_error_ = true;
    }
  }
  if (can_fd_ < 0) return;
  char buffer[8192];
  for (int i = 0; i < 16; ++i) {
    const ssize_t n = ::read(can_fd_, buffer, sizeof buffer);
    if (n <= 0) break;  // end of the file for now: it may grow
    refs_.clear();
    follower_.feed(std::string_view(buffer, static_cast<size_t>(n)), refs_);
    for (const auto& r : refs_) estimator_.push_reference(r);
  }
  // What the reference file holds that is not the reference: said once each.
  if (follower_.bad_lines() > 0 && !said_can_bad_line_) {
    said_can_bad_line_ = true;
    daemon::log(daemon::LogLevel::kWarning,
                "--can-log {}:{}: {}: lines that are not candump -l text are skipped (counted at the end)",
                can_log_.string(), follower_.first_bad_line().line, follower_.first_bad_line().reason);
  }
  const can::ReferenceStats& st = follower_.stats();
  if (!said_no_reference_ && st.matched == 0 && (st.frames >= 1000 || follower_.bad_lines() >= 1000)) {
    said_no_reference_ = true;
    daemon::log(daemon::LogLevel::kWarning,
                "--can-log {}: no reference message (identifier 0x{:08X}) among its first {} frames and {} bad lines; "
                "the reference pose stays empty",
                can_log_.string(), decoder_.layout().identifier(), st.frames, follower_.bad_lines());
  }
}

}  // namespace boomsense::live
