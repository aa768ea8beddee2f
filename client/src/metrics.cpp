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

}  // namespace

void format_server_metrics(PrometheusText& m, const std::vector<ServerMetrics>& sv) {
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

}

void MetricsRegistry::set_servers(std::vector<ServerMetrics> servers) {
  std::lock_guard lock(mutex_);
  servers_ = std::move(servers);
}

void MetricsRegistry::set_section(const std::string& name, MetricsSection section) {
  std::lock_guard lock(mutex_);
  for (auto& [n, sec] : sections_)
    if (n == name) {
      sec = std::move(section);
      return;
    }
  sections_.emplace_back(name, std::move(section));
}

std::string MetricsRegistry::exposition(const MetricsSection& extra) const {
  std::vector<ServerMetrics> servers;
  std::vector<std::pair<std::string, MetricsSection>> sections;
  {
    std::lock_guard lock(mutex_);
    servers = servers_;
    sections = sections_;
  }
  // Formatted outside the lock: each section holds copies of its values.
  PrometheusText m;
  format_server_metrics(m, servers);
  for (const auto& [name, section] : sections)
    if (section) section(m);
  if (extra) extra(m);
  return m.text();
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

}  // namespace boomsense::client
