#include "boomsense/timing/clock_aligner.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace boomsense::timing {
namespace {

double cross(const EnvelopePoint& o, const EnvelopePoint& a, const EnvelopePoint& b) noexcept {
  return (a.x_s - o.x_s) * (b.r_us - o.r_us) - (a.r_us - o.r_us) * (b.x_s - o.x_s);
}

int64_t floor_div(int64_t a, int64_t b) noexcept {
  const int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}

int64_t round_to_i64(double v) noexcept { return static_cast<int64_t>(std::llround(v)); }

}  // namespace

EnvelopeLine fit_lower_envelope(std::span<const EnvelopePoint> points, double x_anchor_s, double fallback_b_ppm,
                                double max_b_ppm) {
  // Lower convex hull, Andrew's monotone chain; at equal abscissae only the
  // lowest point can be on it.
  std::vector<EnvelopePoint> hull;
  hull.reserve(points.size());
  for (const EnvelopePoint& p : points) {
    if (!hull.empty() && hull.back().x_s == p.x_s) {
      if (p.r_us >= hull.back().r_us) continue;
      hull.pop_back();
    }
    while (hull.size() >= 2 && cross(hull[hull.size() - 2], hull.back(), p) <= 0.0) hull.pop_back();
    hull.push_back(p);
  }
  EnvelopeLine line;
  if (hull.size() == 1) {
    line.b_ppm = std::clamp(fallback_b_ppm, -max_b_ppm, max_b_ppm);
  } else {
    size_t i = 0;
    while (i + 2 < hull.size() && hull[i + 1].x_s < x_anchor_s) ++i;
    line.b_ppm = (hull[i + 1].r_us - hull[i].r_us) / (hull[i + 1].x_s - hull[i].x_s);
  }
  const bool clamped = std::abs(line.b_ppm) > max_b_ppm;
  line.b_ppm = std::clamp(line.b_ppm, -max_b_ppm, max_b_ppm);
  if (hull.size() == 1 || clamped) {
    // Highest line of that slope below every point.
    double a = hull[0].r_us - line.b_ppm * hull[0].x_s;
    for (const EnvelopePoint& p : hull) a = std::min(a, p.r_us - line.b_ppm * p.x_s);
    line.a_us = a;
  } else {
    size_t i = 0;
    while (i + 2 < hull.size() && hull[i + 1].x_s < x_anchor_s) ++i;
    line.a_us = hull[i].r_us - line.b_ppm * hull[i].x_s;
  }
  return line;
}

ClockAligner::ClockAligner(ClockAlignerParams params) : params_(params) {
  state_.min_delay_s = params_.min_delay_s;
  bin_us_ = std::max<int64_t>(1000, round_to_i64(params_.bin_s * 1e6));
}

void ClockAligner::restart(int64_t device_ext_us, int64_t recv_us) {
  state_.origin_device_us = device_ext_us;
  state_.origin_host_us = recv_us;
  state_.bins.clear();
  state_.have_fit = false;
  state_.bin_open = false;
  state_.above_since_s = -1.0;
  state_.line = {};
}

int64_t ClockAligner::to_cabin(int64_t device_ext_us) const {
  const int64_t x_us = device_ext_us - state_.origin_device_us;
  const double x_s = static_cast<double>(x_us) * 1e-6;
  double r_us = 0.0;
  if (state_.have_fit)
    r_us = line_at(x_s);
  else if (state_.bin_open)
    r_us = state_.bin_min.r_us;  // first bin: offset only
  return state_.origin_host_us + x_us + round_to_i64(r_us - params_.min_delay_s * 1e6);
}

void ClockAligner::close_bin() {
  state_.bins.push_back(state_.bin_min);
  while (state_.bins.size() > 1 && state_.bins.back().x_s - state_.bins.front().x_s > params_.window_s)
    state_.bins.pop_front();
  double mean_x = 0.0;
  for (const EnvelopePoint& p : state_.bins) mean_x += p.x_s;
  mean_x /= static_cast<double>(state_.bins.size());
  const std::vector<EnvelopePoint> pts(state_.bins.begin(), state_.bins.end());
  state_.line = fit_lower_envelope(pts, mean_x, state_.have_fit ? state_.line.b_ppm : 0.0, params_.max_drift_ppm);
  state_.have_fit = true;
}

int64_t ClockAligner::push(uint32_t device_us, int64_t recv_us) {
  ++state_.samples;
  if (!state_.started) {
    state_.started = true;
    restart(state_.unwrap.unwrap(device_us, recv_us), recv_us);
  }
  int64_t ext = state_.unwrap.unwrap(device_us, recv_us);
  int64_t x_us = ext - state_.origin_device_us;
  double x_s = static_cast<double>(x_us) * 1e-6;
  double r_us = static_cast<double>(recv_us - state_.origin_host_us - x_us);

  if (state_.have_fit || state_.bin_open) {
    const double predicted = state_.have_fit ? line_at(x_s) : state_.bin_min.r_us;
    const double resid_us = r_us - predicted;
    const double threshold_us = params_.reset_threshold_s * 1e6;
    bool reset = resid_us < -threshold_us;  // a delay cannot be negative
    if (resid_us > threshold_us) {
      if (state_.above_since_s < 0.0) state_.above_since_s = x_s;
      reset = reset || x_s - state_.above_since_s > params_.reset_after_s;
    } else {
      state_.above_since_s = -1.0;
    }
    if (reset) {
      ++state_.resets;
      state_.unwrap.reset();
      ext = state_.unwrap.unwrap(device_us, recv_us);
      restart(ext, recv_us);
      x_us = 0;
      x_s = 0.0;
      r_us = 0.0;
    }
  }

  const int64_t bin = floor_div(x_us, bin_us_);
  const EnvelopePoint p{x_s, r_us};
  const double b = state_.have_fit ? state_.line.b_ppm : 0.0;
  if (!state_.bin_open) {
    state_.bin_open = true;
    state_.current_bin = bin;
    state_.bin_min = p;
  } else if (bin > state_.current_bin) {
    close_bin();
    state_.current_bin = bin;
    state_.bin_min = p;
  } else if (bin == state_.current_bin && p.r_us - b * p.x_s < state_.bin_min.r_us - b * state_.bin_min.x_s) {
    state_.bin_min = p;
  }
  // A late sample of an already closed bin only gets mapped.
  return to_cabin(ext);
}

int64_t ClockAligner::map(uint32_t device_us) const { return to_cabin(state_.unwrap.peek(device_us)); }

ClockEstimate ClockAligner::estimate() const {
  ClockEstimate e;
  e.drift_ppm = state_.line.b_ppm;
  e.bins = state_.bins.size();
  e.converged = state_.bins.size() >= 2;
  return e;
}

std::vector<int64_t> align_offline(std::span<const uint32_t> device_us, std::span<const int64_t> recv_us,
                                   const ClockAlignerParams& params, uint64_t* resets) {
  const size_t n = std::min(device_us.size(), recv_us.size());
  std::vector<int64_t> out(n);
  if (n == 0) return out;

  // Pass 1: segment boundaries (restarts) and each segment's drift, as online.
  std::vector<size_t> starts{0};
  std::vector<double> drift_ppm;
  ClockAligner online(params);
  for (size_t i = 0; i < n; ++i) {
    const uint64_t before = online.resets();
    const double b = online.estimate().drift_ppm;
    online.push(device_us[i], recv_us[i]);
    if (online.resets() != before) {
      starts.push_back(i);
      drift_ppm.push_back(b);
    }
  }
  drift_ppm.push_back(online.estimate().drift_ppm);
  starts.push_back(n);
  if (resets != nullptr) *resets = online.resets();

  const int64_t bin_us = std::max<int64_t>(1000, round_to_i64(params.bin_s * 1e6));
  const double half_window_s = params.window_s / 2.0;
  for (size_t seg = 0; seg + 1 < starts.size(); ++seg) {
    const size_t first = starts[seg];
    const size_t last = starts[seg + 1];
    const double b0 = drift_ppm[seg];
    CounterUnwrapper unwrap;
    const int64_t origin_device = unwrap.unwrap(device_us[first], recv_us[first]);
    const int64_t origin_host = recv_us[first];
    std::vector<int64_t> x_us(last - first);
    std::map<int64_t, EnvelopePoint> bins;  // bin index -> minimum-delay point
    for (size_t i = first; i < last; ++i) {
      const int64_t x = (i == first ? origin_device : unwrap.unwrap(device_us[i], recv_us[i])) - origin_device;
      x_us[i - first] = x;
      const EnvelopePoint p{static_cast<double>(x) * 1e-6, static_cast<double>(recv_us[i] - origin_host - x)};
      auto [it, inserted] = bins.try_emplace(floor_div(x, bin_us), p);
      if (!inserted && p.r_us - b0 * p.x_s < it->second.r_us - b0 * it->second.x_s) it->second = p;
    }
    std::vector<int64_t> keys;
    std::vector<EnvelopePoint> pts;
    for (const auto& [k, p] : bins) {
      keys.push_back(k);
      pts.push_back(p);
    }
    // Each bin's line from the bins within +-window/2 of it.
    std::map<int64_t, EnvelopeLine> lines;
    size_t lo = 0;
    size_t hi = 0;
    for (size_t j = 0; j < pts.size(); ++j) {
      while (pts[lo].x_s < pts[j].x_s - half_window_s) ++lo;
      while (hi < pts.size() && pts[hi].x_s <= pts[j].x_s + half_window_s) ++hi;
      const std::span<const EnvelopePoint> window(pts.data() + lo, hi - lo);
      double mean_x = 0.0;
      for (const EnvelopePoint& p : window) mean_x += p.x_s;
      mean_x /= static_cast<double>(window.size());
      lines[keys[j]] = fit_lower_envelope(window, mean_x, b0, params.max_drift_ppm);
    }
    for (size_t i = first; i < last; ++i) {
      const int64_t x = x_us[i - first];
      const EnvelopeLine& line = lines[floor_div(x, bin_us)];
      const double x_s = static_cast<double>(x) * 1e-6;
      out[i] = origin_host + x + round_to_i64(line.a_us + line.b_ppm * x_s - params.min_delay_s * 1e6);
    }
  }
  return out;
}

}  // namespace boomsense::timing
