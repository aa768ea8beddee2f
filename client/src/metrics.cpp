#include "boomsense/client/metrics.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "boomsense/daemon/prometheus.hpp"

namespace boomsense::client {

namespace {

using daemon::PrometheusLabels;
using daemon::PrometheusText;
using T = PrometheusText::Type;

void per_server(PrometheusText& m, const std::vector<ServerMetrics>& servers, const char* name, T type,
                const char* help, uint64_t (*value)(const ServerMetrics&)) {
  m.family(name, type, help);
  for (const auto& s : servers) m.sample(name, {{"server", s.server}, {"unit", s.units}}, value(s));
}

PrometheusLabels unit_labels(const UnitMetrics& u) {
  return {{"unit", std::to_string(u.unit)}, {"serial", std::to_string(u.serial)}, {"server", u.server}};
}

void per_unit(PrometheusText& m, const std::vector<UnitMetrics>& units, const char* name, T type, const char* help,
              double (*value)(const UnitMetrics&)) {
  m.family(name, type, help);
  for (const auto& u : units)
    if (u.seen) m.sample(name, unit_labels(u), value(u));
}

void scalar(PrometheusText& m, const char* name, T type, const char* help, uint64_t value) {
  m.family(name, type, help);
  m.sample(name, {}, value);
}

}  // namespace

std::string format_metrics(const MetricsSnapshot& s) {
  PrometheusText m;
  const auto& sv = s.servers;
  per_server(m, sv, "boomsense_client_datagrams_total", T::kCounter, "Datagrams accepted from the server.",
             [](const ServerMetrics& x) { return x.datagrams; });
  per_server(m, sv, "boomsense_client_frames_recorded_total", T::kCounter,
             "Frames written to the recording (each frame once).",
             [](const ServerMetrics& x) { return x.frames_recorded; });
  per_server(m, sv, "boomsense_client_frames_lost_total", T::kCounter,
             "Frames missing from the server's sequence (gaps; a late frame un-counts its gap).",
             [](const ServerMetrics& x) { return x.counts.lost; });
  per_server(m, sv, "boomsense_client_frames_duplicate_total", T::kCounter,
             "Frames received again (same session and sequence) and not written again.",
             [](const ServerMetrics& x) { return x.counts.duplicates; });
  per_server(m, sv, "boomsense_client_datagrams_foreign_total", T::kCounter,
             "Datagrams on the server's port from another source address (dropped).",
             [](const ServerMetrics& x) { return x.counts.foreign; });
  per_server(m, sv, "boomsense_client_malformed_total", T::kCounter,
             "Datagrams with a bad envelope plus frames with a bad checksum (never recorded).",
             [](const ServerMetrics& x) { return x.counts.malformed; });
  per_server(m, sv, "boomsense_client_frames_suspect_total", T::kCounter,
             "Frames of a sequence jump or session never confirmed (not recorded).",
             [](const ServerMetrics& x) { return x.counts.suspect; });
  per_server(m, sv, "boomsense_client_command_channel_connected", T::kGauge,
             "1 while the server's TCP command channel is connected.",
             [](const ServerMetrics& x) { return uint64_t{x.command_connected ? 1u : 0u}; });
  m.family("boomsense_client_path_delay_seconds", T::kGauge,
           "Minimum one-way delay of the server's path (half the smallest ping round trip, plus --usb-delay-us).");
  for (const auto& x : sv)
    if (x.path_delay_s)
      m.sample("boomsense_client_path_delay_seconds", {{"server", x.server}, {"unit", x.units}}, *x.path_delay_s);

  const EstimatorMetrics& e = s.estimator;
  scalar(m, "boomsense_client_estimator_running", T::kGauge, "1 when the online estimator runs (--calib).",
         e.running ? 1u : 0u);
  per_unit(m, e.units, "boomsense_client_unit_frames_total", T::kCounter, "Frames of the unit the estimator took.",
           [](const UnitMetrics& u) { return static_cast<double>(u.frames); });
  per_unit(m, e.units, "boomsense_client_unit_rate_hertz", T::kGauge, "Frames of the unit received in the last second.",
           [](const UnitMetrics& u) { return u.rate_hz; });
  per_unit(m, e.units, "boomsense_client_unit_temperature_celsius", T::kGauge, "The unit's smoothed temperature.",
           [](const UnitMetrics& u) { return u.temp_degC; });
  per_unit(m, e.units, "boomsense_client_unit_clock_offset_seconds", T::kGauge,
           "Clock alignment: cabin time minus device time (the device's power-on on the cabin clock).",
           [](const UnitMetrics& u) { return u.clock_offset_s; });
  per_unit(m, e.units, "boomsense_client_unit_clock_offset_change_seconds", T::kGauge,
           "Clock alignment: the offset's change since the unit's first estimate.",
           [](const UnitMetrics& u) { return u.clock_offset_change_s; });
  per_unit(m, e.units, "boomsense_client_unit_clock_drift_ppm", T::kGauge,
           "Clock alignment: the device clock's rate error against the cabin clock, parts per million.",
           [](const UnitMetrics& u) { return u.clock_drift_ppm; });
  per_unit(m, e.units, "boomsense_client_unit_at_rest", T::kGauge, "1 while the unit is at rest.",
           [](const UnitMetrics& u) { return u.at_rest ? 1.0 : 0.0; });
  scalar(m, "boomsense_client_rows_estimated_total", T::kCounter, "Recorded rows fed to the online estimator.", e.rows);
  scalar(m, "boomsense_client_angle_outputs_total", T::kCounter, "Joint-angle outputs of the online estimator.",
         e.angle_outputs);
  scalar(m, "boomsense_client_impacts_detected_total", T::kCounter, "Impacts detected and located.",
         e.impacts_detected);
  scalar(m, "boomsense_client_reference_samples_total", T::kCounter, "CAN reference samples received.",
         e.reference_samples);
  scalar(m, "boomsense_client_unknown_serial_frames_total", T::kCounter,
         "Frames of serials the crane's [units] table does not list.", e.unknown_serial);
  m.family("boomsense_client_frame_to_angle_latency_seconds", T::kHistogram,
           "Kernel receive stamp of the frame that completed a joint-angle output to the output's publication.");
  m.histogram("boomsense_client_frame_to_angle_latency_seconds", {}, e.frame_to_angle.upper_bounds_s,
              e.frame_to_angle.cumulative, e.frame_to_angle.sum_s, e.frame_to_angle.count);

  const PageMetrics& p = s.page;
  scalar(m, "boomsense_client_page_clients", T::kGauge, "Page-server connections open now.", p.clients_connected);
  scalar(m, "boomsense_client_page_event_streams", T::kGauge, "Of those, /events streams (live pages).",
         p.event_streams);
  scalar(m, "boomsense_client_page_connections_total", T::kCounter, "Page-server connections accepted.",
         p.connections_total);
  scalar(m, "boomsense_client_page_events_sent_total", T::kCounter, "Snapshots sent to /events streams.",
         p.events_sent);
  scalar(m, "boomsense_client_page_events_dropped_total", T::kCounter,
         "Snapshots skipped for a stream whose buffer was full (a slow browser).", p.events_dropped);
  scalar(m, "boomsense_client_page_connections_timed_out_total", T::kCounter, "Page-server connections closed as idle.",
         p.timed_out);

  const MqttMetrics& q = s.mqtt;
  scalar(m, "boomsense_client_mqtt_enabled", T::kGauge, "1 when an MQTT publisher runs (--mqtt).", q.enabled ? 1u : 0u);
  scalar(m, "boomsense_client_mqtt_connected", T::kGauge, "1 while the MQTT broker connection is up.",
         q.connected ? 1u : 0u);
  scalar(m, "boomsense_client_mqtt_connects_total", T::kCounter, "Successful connections to the MQTT broker.",
         q.connects);
  m.family("boomsense_client_mqtt_messages_published_total", T::kCounter, "MQTT messages handed to the broker.");
  for (const auto& [topic, n] : q.published_by_topic)
    m.sample("boomsense_client_mqtt_messages_published_total", {{"topic", topic}}, n);
  scalar(m, "boomsense_client_mqtt_messages_dropped_total", T::kCounter,
         "MQTT messages dropped (broker away, socket busy, queue full).", q.dropped);
  scalar(m, "boomsense_client_mqtt_impacts_pending", T::kGauge,
         "Impacts not yet acknowledged by the MQTT broker (kept while it is away).", q.impacts_pending);
  return m.text();
}

void MetricsRegistry::set_servers(std::vector<ServerMetrics> servers) {
  std::lock_guard lock(mutex_);
  latest_.servers = std::move(servers);
}

void MetricsRegistry::set_estimator(EstimatorMetrics estimator) {
  std::lock_guard lock(mutex_);
  latest_.estimator = std::move(estimator);
}

void MetricsRegistry::set_mqtt(MqttMetrics mqtt) {
  std::lock_guard lock(mutex_);
  latest_.mqtt = std::move(mqtt);
}

std::string ClientStatusLine::line(int64_t now_mono_us, const std::vector<ServerStats>& stats,
                                   const std::vector<StatusBoard::ServerCounts>& counts) {
  const int64_t elapsed_us = std::max<int64_t>(now_mono_us - last_us_, 1);
  last_frames_.resize(stats.size(), 0);
  uint64_t new_frames = 0, total = 0, lost = 0, duplicates = 0;
  size_t sending = 0;
  for (size_t i = 0; i < stats.size(); ++i) {
    const uint64_t n = stats[i].frames_recorded - last_frames_[i];
    new_frames += n;
    sending += n > 0 ? 1 : 0;
    total += stats[i].frames_recorded;
    last_frames_[i] = stats[i].frames_recorded;
  }
  for (const auto& k : counts) {
    lost += k.lost;
    duplicates += k.duplicates;
  }
  last_us_ = now_mono_us;
  return fmt::format("{:.0f} frames/s from {} of {} server(s); recorded {}, lost {}, duplicates {}",
                     static_cast<double>(new_frames) * 1e6 / static_cast<double>(elapsed_us), sending, stats.size(),
                     total, lost, duplicates);
}

MetricsSnapshot MetricsRegistry::snapshot() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

}  // namespace boomsense::client
