#include "boomsense/impacts/detector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace boomsense::impacts {

int ImpactEvent::detected_count() const {
  int n = 0;
  for (const auto& u : units) n += u.detected ? 1 : 0;
  return n;
}

DesignDocumentDetector::DesignDocumentDetector(const DesignDocumentDetectorParams& params) : params_(params) {
  // 1 kHz units: room for buffer_s of samples with a safety factor for jitter.
  const auto capacity = static_cast<size_t>(std::ceil(params_.buffer_s * 1500.0)) + 16;
  for (auto& ring : memory_.rings) ring.data.resize(capacity);
}

void DesignDocumentDetector::push(const UnitSample& sample) {
  const int unit = sample.unit;
  const double t_s = sample.t_s, m = sample.transient_mps2;
  if (unit < 1 || unit > kUnitCount || !std::isfinite(t_s) || !std::isfinite(m)) {
    ++stats_.samples_rejected;
    return;
  }
  const auto index = static_cast<size_t>(unit - 1);
  Ring& ring = memory_.rings[index];
  if (t_s <= ring.last_t_s) {
    ++stats_.samples_rejected;
    return;
  }
  if (ring.size == 0) ring.first_t_s = t_s;
  ring.last_t_s = t_s;
  if (ring.size == ring.data.size()) {
    ring.head = (ring.head + 1) % ring.data.size();
    --ring.size;
  }
  ring.data[(ring.head + ring.size) % ring.data.size()] = {t_s, m};
  ++ring.size;
  while (ring.size > 0 && ring.at(0).t_s < t_s - params_.buffer_s) {
    ring.head = (ring.head + 1) % ring.data.size();
    --ring.size;
  }
  memory_.newest_s = std::max(memory_.newest_s, t_s);
  // Section 4.4.1: the magnitude crossing the threshold opens an event.
  const double threshold = params_.trigger_threshold_mps2[index];
  const bool rising = m > threshold && ring.previous_mps2 <= threshold;
  if (rising && t_s >= ring.first_t_s + params_.warmup_s && t_s > memory_.last_trigger_s + params_.merge_s) {
    memory_.pending_triggers_s.push_back(t_s);
    memory_.last_trigger_s = t_s;
    ++stats_.triggers;
  }
  ring.previous_mps2 = m;
  maybe_close(memory_.newest_s);
}

void DesignDocumentDetector::maybe_close(double now_s) {
  memory_.close_complete(memory_.rings, now_s, (1.0 - params_.pre_fraction) * params_.window_s, params_.stale_unit_s,
                         params_.max_wait_s, [this](double trigger_s) { close_event(trigger_s); });
}

void DesignDocumentDetector::flush() {
  memory_.close_all([this](double trigger_s) { close_event(trigger_s); });
}

UnitOnset DesignDocumentDetector::analyse_unit(int index, double trigger_s) const {
  UnitOnset onset;
  const Ring& ring = memory_.rings[static_cast<size_t>(index)];
  const double window_start_s = trigger_s - params_.pre_fraction * params_.window_s;
  const double window_end_s = window_start_s + params_.window_s;
  const double search_start_s = trigger_s - params_.onset_range_s;
  const double search_end_s = trigger_s + params_.onset_range_s;
  // Eq. 10 statistics over the pre-trigger third of the window, ending
  // before the detection search begins.
  double sum = 0, sum_sq = 0;
  size_t n_pre = 0;
  size_t search_first = ring.size, search_last = 0, last = 0;
  for (size_t i = 0; i < ring.size; ++i) {
    const Sample& s = ring.at(i);
    if (s.t_s < window_start_s || s.t_s > window_end_s) continue;
    last = i;
    if (s.t_s < search_start_s) {
      sum += s.m_mps2;
      sum_sq += s.m_mps2 * s.m_mps2;
      ++n_pre;
    } else if (s.t_s <= search_end_s) {
      if (search_first == ring.size) search_first = i;
      search_last = i;
    }
  }
  if (search_first == ring.size) return onset;
  const double mean = n_pre ? sum / static_cast<double>(n_pre) : 0.0;
  const double var =
      n_pre > 1 ? std::max(0.0, (sum_sq - static_cast<double>(n_pre) * mean * mean) / static_cast<double>(n_pre - 1))
                : 0.0;
  const double tau = std::max(mean + params_.tau_sigma_factor * std::sqrt(var) + params_.tau_margin_mps2,
                              params_.tau_min_mps2[static_cast<size_t>(index)]);
  onset.noise_mps2 = tau;
  for (size_t i = search_first; i <= search_last; ++i) {
    if (ring.at(i).m_mps2 <= tau) continue;
    onset.detected = true;
    onset.crossing_s = onset.onset_s = ring.at(i).t_s;
    double peak = 0;
    for (size_t k = i; k <= last; ++k) peak = std::max(peak, ring.at(k).m_mps2);
    onset.peak_mps2 = peak;
    onset.snr = peak / tau;
    break;
  }
  return onset;
}

void DesignDocumentDetector::close_event(double trigger_s) {
  ImpactEvent event;
  event.trigger_s = trigger_s;
  for (int u = 0; u < kUnitCount; ++u) event.units[static_cast<size_t>(u)] = analyse_unit(u, trigger_s);
  if (event.detected_count() < params_.min_units) {
    ++stats_.single_unit_discarded;
    return;
  }
  // The primary unit: the first detection (section 4.4.2); ties go to the
  // lower unit number, as a scan from the tool would find it.
  int primary = -1;
  for (int u = 0; u < kUnitCount; ++u) {
    const UnitOnset& o = event.units[static_cast<size_t>(u)];
    if (o.detected && (primary < 0 || o.onset_s < event.units[static_cast<size_t>(primary)].onset_s)) primary = u;
  }
  event.primary_unit = primary + 1;
  event.time_s = event.units[static_cast<size_t>(primary)].onset_s;
  // Section 4.4.3: the magnitude is the primary unit's largest transient.
  event.magnitude_mps2 = event.units[static_cast<size_t>(primary)].peak_mps2;
  ++stats_.events;
  events_.push_back(event);
}

DesignDocumentDetector::State DesignDocumentDetector::state() const { return {memory_, events_, stats_}; }

void DesignDocumentDetector::set_state(const State& state) {
  for (size_t k = 0; k < memory_.rings.size(); ++k)
    if (state.memory.rings[k].data.size() != memory_.rings[k].data.size())
      throw std::invalid_argument(
          "DesignDocumentDetector::set_state: a state of a detector with another buffer length");
  memory_ = state.memory;
  events_ = state.events;
  stats_ = state.stats;
}

}  // namespace boomsense::impacts
