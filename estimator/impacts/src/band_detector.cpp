#include "boomsense/impacts/band_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace boomsense::impacts {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

BandDetector::BandDetector(const BandDetectorParams& params) : params_(params) {
  // 4th-order Butterworth high-pass as two biquads (bilinear transform with
  // pre-warping; R. Bristow-Johnson's cookbook form), pole Q = 1/(2 cos(k pi/8)).
  const double w0 = 2.0 * kPi * params_.highpass_hz / params_.sample_rate_hz;
  const std::array<double, 2> q{1.0 / (2.0 * std::cos(kPi / 8.0)), 1.0 / (2.0 * std::cos(3.0 * kPi / 8.0))};
  for (size_t s = 0; s < 2; ++s) {
    const double alpha = std::sin(w0) / (2.0 * q[s]), c = std::cos(w0), a0 = 1.0 + alpha;
    coeff_[s] = {(1.0 + c) / 2.0 / a0, -(1.0 + c) / a0, (1.0 + c) / 2.0 / a0, -2.0 * c / a0, (1.0 - alpha) / a0};
  }
  const auto capacity = static_cast<size_t>(std::ceil(params_.buffer_s * params_.sample_rate_hz * 1.5)) + 16;
  for (auto& u : memory_.units) u.ring.resize(capacity);
}

double BandDetector::noise_floor_mps2(int unit) const {
  if (unit < 1 || unit > kUnitCount) return 0.0;
  return std::sqrt(memory_.units[static_cast<size_t>(unit - 1)].floor2);
}

double BandDetector::highpass(Unit& u, size_t axis, double x) const {
  for (size_t s = 0; s < 2; ++s) {
    const auto& c = coeff_[s];
    Biquad& f = u.hp[axis][s];
    const double y = c[0] * x + f.s1;
    f.s1 = c[1] * x - c[3] * y + f.s2;
    f.s2 = c[2] * x - c[4] * y;
    x = y;
  }
  return x;
}

void BandDetector::reset_filter(Unit& u, const std::array<double, 3>& accel) const {
  // Steady state for a constant input x0: the output is 0 (a high-pass has no
  // DC gain), s2 = b2 x0 and s1 = -b0 x0 in the first section; the second
  // section sees 0.
  for (size_t axis = 0; axis < 3; ++axis) {
    u.hp[axis][0] = {-coeff_[0][0] * accel[axis], coeff_[0][2] * accel[axis]};
    u.hp[axis][1] = {};
  }
}

double BandDetector::background_rms(const Unit& u, size_t index) const {
  // RMS of m over [t - gap - window, t - gap] before sample `index`.
  const double t = u.at(index).t_s;
  double sum = 0;
  size_t n = 0;
  for (size_t i = index; i-- > 0;) {
    const Sample& s = u.at(i);
    if (s.t_s > t - params_.background_gap_s) continue;
    if (s.t_s < t - params_.background_gap_s - params_.background_window_s) break;
    sum += s.e_m2ps4;
    ++n;
  }
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

void BandDetector::push(const UnitSample& sample) {
  const int unit = sample.unit;
  bool finite = std::isfinite(sample.t_s) && std::isfinite(sample.transient_mps2);
  for (double a : sample.accel_mps2) finite = finite && std::isfinite(a);
  if (unit < 1 || unit > kUnitCount || !finite) {
    ++stats_.samples_rejected;
    return;
  }
  Unit& u = memory_.units[static_cast<size_t>(unit - 1)];
  if (sample.t_s <= u.last_t_s) {
    ++stats_.samples_rejected;
    return;
  }
  if (!u.started || sample.t_s - u.last_t_s > params_.gap_s) {
    reset_filter(u, sample.accel_mps2);
    if (!u.started) u.first_t_s = sample.t_s;
    u.started = true;
    u.settled_after_s = sample.t_s + params_.settle_s;
  }
  u.last_t_s = sample.t_s;
  double e = 0;
  for (size_t axis = 0; axis < 3; ++axis) {
    const double y = highpass(u, axis, sample.accel_mps2[axis]);
    e += y * y;
  }
  // Noise floor: plain mean of m^2 during warm-up, then the clamped running
  // mean (an event lifts it by at most floor_clamp^2 per sample).
  const double dt = 1.0 / params_.sample_rate_hz;
  if (sample.t_s < u.first_t_s + params_.warmup_s) {
    u.warmup_sum += e;
    ++u.warmup_n;
    u.floor2 = u.warmup_sum / static_cast<double>(u.warmup_n);
  } else {
    const double cap = params_.floor_clamp * params_.floor_clamp * u.floor2;
    u.floor2 += std::min(dt / params_.floor_tau_s, 1.0) * (std::min(e, cap) - u.floor2);
  }
  const double floor = std::sqrt(u.floor2);
  if (u.size == u.ring.size()) {
    u.head = (u.head + 1) % u.ring.size();
    --u.size;
  }
  u.ring[(u.head + u.size) % u.ring.size()] = {sample.t_s, e, floor, sample.transient_mps2};
  ++u.size;
  while (u.size > 0 && u.at(0).t_s < sample.t_s - params_.buffer_s) {
    u.head = (u.head + 1) % u.ring.size();
    --u.size;
  }
  memory_.newest_s = std::max(memory_.newest_s, sample.t_s);

  const double m = std::sqrt(e);
  const bool armed = sample.t_s >= u.first_t_s + params_.warmup_s && sample.t_s >= u.settled_after_s;
  if (armed && m > params_.trigger_snr * floor && sample.t_s > memory_.last_trigger_s + params_.merge_s &&
      m > params_.rise_ratio * background_rms(u, u.size - 1)) {
    memory_.pending_triggers_s.push_back(sample.t_s);
    memory_.last_trigger_s = sample.t_s;
    ++stats_.triggers;
  }
  maybe_close(memory_.newest_s);
}

void BandDetector::maybe_close(double now_s) {
  const double span_s = params_.search_after_s + params_.peak_window_s + params_.magnitude_window_s;
  memory_.close_complete(memory_.units, now_s, span_s, params_.stale_unit_s, params_.max_wait_s,
                         [this](double trigger_s) { close_event(trigger_s); });
}

void BandDetector::flush() {
  memory_.close_all([this](double trigger_s) { close_event(trigger_s); });
}

UnitOnset BandDetector::analyse_unit(const Unit& u, double trigger_s) const {
  UnitOnset onset;
  if (u.size == 0) return onset;
  // The first crossing of participate_snr floors (and of the recent
  // background, so a unit still ringing from earlier does not take part on
  // its ring-down) within the search window.
  size_t crossing = u.size;
  for (size_t i = 0; i < u.size; ++i) {
    const Sample& s = u.at(i);
    if (s.t_s < trigger_s - params_.search_before_s) continue;
    if (s.t_s > trigger_s + params_.search_after_s) break;
    if (s.t_s < u.first_t_s + params_.warmup_s) continue;
    const double level = params_.participate_snr * s.floor_mps2;
    if (s.e_m2ps4 > level * level && std::sqrt(s.e_m2ps4) > params_.rise_ratio * background_rms(u, i)) {
      crossing = i;
      break;
    }
  }
  if (crossing == u.size) return onset;
  const Sample& c = u.at(crossing);
  onset.detected = true;
  onset.crossing_s = c.t_s;
  onset.noise_mps2 = c.floor_mps2;
  // AIC pick over [crossing - aic_window, crossing + aic_after]: the split k
  // minimising k log(mean(e[0..k))) + (N - k) log(mean(e[k..N))).
  size_t first = crossing, last = crossing;
  while (first > 0 && u.at(first - 1).t_s >= c.t_s - params_.aic_window_s) --first;
  while (last + 1 < u.size && u.at(last + 1).t_s <= c.t_s + params_.aic_after_s) ++last;
  const size_t n = last - first + 1;
  size_t pick = crossing;
  if (n >= 6) {
    double total = 0;
    for (size_t i = first; i <= last; ++i) total += u.at(i).e_m2ps4;
    double head = 0, best = std::numeric_limits<double>::infinity();
    constexpr double kTiny = 1e-18;
    for (size_t k = 1; k < n; ++k) {
      head += u.at(first + k - 1).e_m2ps4;
      if (k < 2 || n - k < 2) continue;
      const double kk = static_cast<double>(k), rest = static_cast<double>(n - k);
      const double aic = kk * std::log(head / kk + kTiny) + rest * std::log((total - head) / rest + kTiny);
      if (aic < best) {
        best = aic;
        pick = first + k;
      }
    }
  }
  onset.onset_s = u.at(pick).t_s;
  double peak2 = 0;
  for (size_t i = crossing; i < u.size && u.at(i).t_s <= c.t_s + params_.peak_window_s; ++i)
    peak2 = std::max(peak2, u.at(i).e_m2ps4);
  onset.peak_mps2 = std::sqrt(peak2);
  onset.snr = c.floor_mps2 > 0 ? onset.peak_mps2 / c.floor_mps2 : std::numeric_limits<double>::infinity();
  return onset;
}

void BandDetector::close_event(double trigger_s) {
  ImpactEvent event;
  event.trigger_s = trigger_s;
  for (int k = 0; k < kUnitCount; ++k)
    event.units[static_cast<size_t>(k)] = analyse_unit(memory_.units[static_cast<size_t>(k)], trigger_s);
  if (event.detected_count() < params_.min_units) {
    ++stats_.single_unit_discarded;
    return;
  }
  // The primary unit: the earliest arrival; a tie goes to the earlier crossing.
  int primary = -1;
  for (int k = 0; k < kUnitCount; ++k) {
    const UnitOnset& o = event.units[static_cast<size_t>(k)];
    if (!o.detected) continue;
    if (primary < 0) {
      primary = k;
      continue;
    }
    const UnitOnset& best = event.units[static_cast<size_t>(primary)];
    if (o.onset_s < best.onset_s || (o.onset_s == best.onset_s && o.crossing_s < best.crossing_s)) primary = k;
  }
  const UnitOnset& p = event.units[static_cast<size_t>(primary)];
  event.primary_unit = primary + 1;
  event.time_s = p.onset_s;
  if (std::abs(event.time_s - memory_.last_event_onset_s) < params_.duplicate_s) {
    ++stats_.duplicates_merged;
    return;
  }
  if (event.time_s - memory_.last_event_onset_s < params_.aftershock_s) {
    bool strong = false;
    for (size_t k = 0; k < kUnitCount; ++k)
      strong = strong || (event.units[k].detected &&
                          event.units[k].peak_mps2 >= params_.aftershock_ratio * memory_.last_event_peak_mps2[k]);
    if (!strong) {
      ++stats_.duplicates_merged;
      return;
    }
  }
  // Section 4.4.3: the magnitude is the primary unit's largest transient
  // acceleration after its onset.
  const Unit& u = memory_.units[static_cast<size_t>(primary)];
  for (size_t i = 0; i < u.size; ++i) {
    const Sample& s = u.at(i);
    if (s.t_s < p.onset_s) continue;
    if (s.t_s > p.onset_s + params_.magnitude_window_s) break;
    event.magnitude_mps2 = std::max(event.magnitude_mps2, s.transient_mps2);
  }
  memory_.last_event_onset_s = event.time_s;
  for (size_t k = 0; k < kUnitCount; ++k)
    memory_.last_event_peak_mps2[k] = event.units[k].detected ? event.units[k].peak_mps2 : 0.0;
  ++stats_.events;
  events_.push_back(event);
}

BandDetector::State BandDetector::state() const { return {memory_, events_, stats_}; }

void BandDetector::set_state(const State& state) {
  for (size_t k = 0; k < memory_.units.size(); ++k)
    if (state.memory.units[k].ring.size() != memory_.units[k].ring.size())
      throw std::invalid_argument("BandDetector::set_state: a state of a detector with another buffer length");
  memory_ = state.memory;
  events_ = state.events;
  stats_ = state.stats;
}

}  // namespace boomsense::impacts
