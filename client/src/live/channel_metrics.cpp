#include "boomsense/live/channel_metrics.hpp"

namespace boomsense::live {

namespace {

using daemon::PrometheusLabels;
using daemon::PrometheusText;
using T = PrometheusText::Type;

PrometheusLabels unit_labels(const UnitMetrics& u) {
  return {{"unit", std::to_string(u.status.unit)}, {"serial", std::to_string(u.status.serial)}, {"server", u.server}};
}

void per_unit(PrometheusText& m, const std::vector<UnitMetrics>& units, const char* name, T type, const char* help,
              double (*value)(const UnitMetrics&)) {
  m.family(name, type, help);
  for (const auto& u : units)
    if (u.status.seen) m.sample(name, unit_labels(u), value(u));
}

}  // namespace

void write_estimator_metrics(PrometheusText& m, const EstimatorMetrics& e) {
  m.scalar("boomsense_client_estimator_running", T::kGauge, "1 when the online estimator runs (--calib).",
           e.running ? 1u : 0u);
  per_unit(m, e.units, "boomsense_client_unit_frames_total", T::kCounter, "Frames of the unit the estimator took.",
           [](const UnitMetrics& u) { return static_cast<double>(u.status.frames); });
  per_unit(m, e.units, "boomsense_client_unit_rate_hertz", T::kGauge, "Frames of the unit received in the last second.",
           [](const UnitMetrics& u) { return u.status.rate_hz; });
  per_unit(m, e.units, "boomsense_client_unit_temperature_celsius", T::kGauge, "The unit's smoothed temperature.",
           [](const UnitMetrics& u) { return u.status.temp_degC; });
  per_unit(m, e.units, "boomsense_client_unit_clock_offset_seconds", T::kGauge,
           "Clock alignment: cabin time minus device time (the device's power-on on the cabin clock).",
           [](const UnitMetrics& u) { return u.status.clock_offset_s; });
  per_unit(m, e.units, "boomsense_client_unit_clock_offset_change_seconds", T::kGauge,
           "Clock alignment: the offset's change since the unit's first estimate.",
           [](const UnitMetrics& u) { return u.status.clock_offset_change_s; });
  per_unit(m, e.units, "boomsense_client_unit_clock_drift_ppm", T::kGauge,
           "Clock alignment: the device clock's rate error against the cabin clock, parts per million.",
           [](const UnitMetrics& u) { return u.status.drift_ppm; });
  per_unit(m, e.units, "boomsense_client_unit_at_rest", T::kGauge, "1 while the unit is at rest.",
           [](const UnitMetrics& u) { return u.status.at_rest ? 1.0 : 0.0; });
  m.scalar("boomsense_client_rows_estimated_total", T::kCounter, "Recorded rows fed to the online estimator.", e.rows);
  m.scalar("boomsense_client_angle_outputs_total", T::kCounter, "Joint-angle outputs of the online estimator.",
           e.angle_outputs);
  m.scalar("boomsense_client_impacts_detected_total", T::kCounter, "Impacts detected and located.",
           e.impacts_detected);
  m.scalar("boomsense_client_reference_samples_total", T::kCounter, "CAN reference samples received.",
           e.reference_samples);
  m.scalar("boomsense_client_unknown_serial_frames_total", T::kCounter,
           "Frames of serials the crane's [units] table does not list.", e.unknown_serial);
  m.family("boomsense_client_frame_to_angle_latency_seconds", T::kHistogram,
           "Kernel receive stamp of the frame that completed a joint-angle output to the output's publication.");
  m.histogram("boomsense_client_frame_to_angle_latency_seconds", {}, e.frame_to_angle.upper_bounds_s,
              e.frame_to_angle.cumulative, e.frame_to_angle.sum_s, e.frame_to_angle.count);
}

void write_page_metrics(PrometheusText& m, const PageMetrics& p) {
  m.scalar("boomsense_client_page_clients", T::kGauge, "Page-server connections open now.", p.clients_connected);
  m.scalar("boomsense_client_page_event_streams", T::kGauge, "Of those, /events streams (live pages).",
           p.event_streams);
  m.scalar("boomsense_client_page_connections_total", T::kCounter, "Page-server connections accepted.",
           p.connections_total);
  m.scalar("boomsense_client_page_events_sent_total", T::kCounter, "Snapshots sent to /events streams.",
           p.events_sent);
  m.scalar("boomsense_client_page_events_dropped_total", T::kCounter,
           "Snapshots skipped for a stream whose buffer was full (a slow browser).", p.events_dropped);
  m.scalar("boomsense_client_page_connections_timed_out_total", T::kCounter, "Page-server connections closed as idle.",
           p.timed_out);
}

void write_mqtt_metrics(PrometheusText& m, const MqttMetrics& q) {
  m.scalar("boomsense_client_mqtt_enabled", T::kGauge, "1 when an MQTT publisher runs (--mqtt).", q.enabled ? 1u : 0u);
  m.scalar("boomsense_client_mqtt_connected", T::kGauge, "1 while the MQTT broker connection is up.",
           q.connected ? 1u : 0u);
  m.scalar("boomsense_client_mqtt_connects_total", T::kCounter, "Successful connections to the MQTT broker.",
           q.connects);
  m.family("boomsense_client_mqtt_messages_published_total", T::kCounter, "MQTT messages handed to the broker.");
  for (const auto& [topic, n] : q.published_by_topic)
    m.sample("boomsense_client_mqtt_messages_published_total", {{"topic", topic}}, n);
  m.scalar("boomsense_client_mqtt_messages_dropped_total", T::kCounter,
           "MQTT messages dropped (broker away, socket busy, queue full).", q.dropped);
  m.scalar("boomsense_client_mqtt_impacts_pending", T::kGauge,
           "Impacts not yet acknowledged by the MQTT broker (kept while it is away).", q.impacts_pending);
}

}  // namespace boomsense::live
