#include "boomsense/calibration/preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace boomsense::calibration {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int64_t kCounterPeriod_us = int64_t{1} << 32;
}  // namespace

std::map<uint32_t, std::vector<protocol::RecordingRow>> split_by_serial(std::span<const protocol::RecordingRow> rows) {
  std::map<uint32_t, std::vector<protocol::RecordingRow>> out;
  for (const auto& row : rows) out[row.frame.serial].push_back(row);
  return out;
}

double corrected_temperature_degC(int32_t temp_raw, double min_degC, double max_degC) {
  double t = protocol::temp_raw_to_degC(temp_raw);
  constexpr double kWrap_degC = 65536.0 / protocol::kTempLsbPerDegC;
  while (t > max_degC && t - kWrap_degC >= min_degC) t -= kWrap_degC;
  while (t < min_degC && t + kWrap_degC <= max_degC) t += kWrap_degC;
  return t;
}

std::vector<int64_t> unwrap_device_us(std::span<const uint32_t> counter_us, std::span<const int64_t> host_time_us) {
  std::vector<int64_t> out(counter_us.size());
  if (counter_us.empty()) return out;
  const bool have_host = host_time_us.size() == counter_us.size();
  out[0] = counter_us[0];
  for (size_t i = 1; i < counter_us.size(); ++i) {
    // Modular difference: correct for any number of wraps as long as
    // consecutive samples are less than one period (71.6 min) apart.
    int64_t step = static_cast<int64_t>(static_cast<uint32_t>(counter_us[i] - counter_us[i - 1]));
    if (have_host) {
      const int64_t host_step = host_time_us[i] - host_time_us[i - 1];
      // Whole periods the host clock saw beyond the modular step.
      if (host_step > kCounterPeriod_us / 2) {
        const double periods =
            std::round(static_cast<double>(host_step - step) / static_cast<double>(kCounterPeriod_us));
        if (periods > 0) step += static_cast<int64_t>(periods) * kCounterPeriod_us;
      }
    }
    out[i] = out[i - 1] + step;
  }
  return out;
}

std::vector<double> manufactured_timestamps_s(std::span<const int64_t> send_time_us) {
  std::vector<double> out(send_time_us.size(), 0.0);
  if (send_time_us.size() < 2) return out;
  const double span_s = static_cast<double>(send_time_us.back() - send_time_us.front()) * 1e-6;
  const double n = static_cast<double>(send_time_us.size() - 1);
  for (size_t i = 0; i < out.size(); ++i) out[i] = span_s * static_cast<double>(i) / n;
  return out;
}

size_t remove_spikes(std::vector<double>& x, double threshold, size_t half_width) {
  const size_t n = x.size();
  if (n < 2 * half_width + 1) return 0;
  // Decide on the original values so a replaced sample does not hide its
  // neighbour's spike, then replace.
  std::vector<std::pair<size_t, double>> fixes;
  std::vector<double> window(2 * half_width + 1);
  for (size_t i = 0; i < n; ++i) {
    // Fast path: within threshold of both direct neighbours means at least
    // three window values lie within threshold of x[i], so the median does
    // too (valid for the 5-sample window; wider windows take the full test).
    if (half_width <= 2 && i > 0 && i + 1 < n && std::abs(x[i] - x[i - 1]) <= threshold &&
        std::abs(x[i] - x[i + 1]) <= threshold)
      continue;
    const size_t lo = i >= half_width ? i - half_width : 0;
    const size_t hi = std::min(n, i + half_width + 1);
    window.assign(x.begin() + static_cast<std::ptrdiff_t>(lo), x.begin() + static_cast<std::ptrdiff_t>(hi));
    const auto mid = window.begin() + static_cast<std::ptrdiff_t>(window.size() / 2);
    std::nth_element(window.begin(), mid, window.end());
    const double median = *mid;
    if (std::abs(x[i] - median) > threshold) fixes.emplace_back(i, median);
  }
  for (const auto& [i, v] : fixes) x[i] = v;
  return fixes.size();
}

std::vector<double> gaussian_smooth_direct(std::span<const double> x, size_t window_samples) {
  const size_t n = x.size();
  std::vector<double> out(n, kNaN);
  if (window_samples < 1 || n < window_samples) return out;
  const size_t half = window_samples / 2;
  const double sigma = static_cast<double>(window_samples) / 8.0;
  std::vector<double> w(window_samples);
  double wsum = 0.0;
  for (size_t k = 0; k < window_samples; ++k) {
    const double d = static_cast<double>(k) - static_cast<double>(half);
    w[k] = std::exp(-0.5 * d * d / (sigma * sigma));
    wsum += w[k];
  }
  for (auto& v : w) v /= wsum;
  for (size_t i = half; i + half < n; ++i) {
    double acc = 0.0;
    for (size_t k = 0; k < window_samples; ++k) acc += w[k] * x[i - half + k];
    out[i] = acc;
  }
  return out;
}

std::vector<double> gaussian_smooth_zero_delay(std::span<const double> x, const SmoothingParams& params) {
  const size_t window = params.window_samples | 1u;  // odd: centred on the sample
  const size_t n = x.size();
  const size_t half = window / 2;
  std::vector<double> out;
  const size_t block = std::max<size_t>(1, window / 200);
  if (block <= 1) {
    out = gaussian_smooth_direct(x, window);
  } else {
    out.assign(n, kNaN);
    if (n >= window) {
      // Block means at block centres; the Gaussian (sigma >= 25 blocks) is
      // sampled at block spacing. Each block's weight is its sample count.
      const size_t nblocks = n / block;
      std::vector<double> mean(nblocks), centre(nblocks);
      for (size_t b = 0; b < nblocks; ++b) {
        double acc = 0.0;
        for (size_t k = 0; k < block; ++k) acc += x[b * block + k];
        mean[b] = acc / static_cast<double>(block);
        centre[b] = static_cast<double>(b * block) + 0.5 * static_cast<double>(block - 1);
      }
      const double sigma = static_cast<double>(window) / 8.0;
      // Smoothed value at each block centre c_b, using blocks within the window.
      const auto reach = static_cast<ptrdiff_t>(half / block);
      std::vector<double> kernel(static_cast<size_t>(2 * reach + 1));
      double ksum = 0.0;
      for (ptrdiff_t j = -reach; j <= reach; ++j) {
        const double d = static_cast<double>(j) * static_cast<double>(block);
        kernel[static_cast<size_t>(j + reach)] = std::exp(-0.5 * d * d / (sigma * sigma));
        ksum += kernel[static_cast<size_t>(j + reach)];
      }
      for (auto& v : kernel) v /= ksum;
      std::vector<double> smooth_block(nblocks, kNaN);
      for (ptrdiff_t b = reach; b + reach < static_cast<ptrdiff_t>(nblocks); ++b) {
        double acc = 0.0;
        for (ptrdiff_t j = -reach; j <= reach; ++j)
          acc += kernel[static_cast<size_t>(j + reach)] * mean[static_cast<size_t>(b + j)];
        smooth_block[static_cast<size_t>(b)] = acc;
      }
      // Linear interpolation between block centres; samples whose full window
      // does not fit stay NaN (design document: "assigned a value of NaN").
      for (size_t i = half; i + half < n; ++i) {
        const double pos = (static_cast<double>(i) - 0.5 * static_cast<double>(block - 1)) / static_cast<double>(block);
        const auto b0 = static_cast<ptrdiff_t>(std::floor(pos));
        const double f = pos - static_cast<double>(b0);
        const auto at = [&](ptrdiff_t b) {
          return b >= 0 && b < static_cast<ptrdiff_t>(nblocks) ? smooth_block[static_cast<size_t>(b)] : kNaN;
        };
        double v0 = at(b0), v1 = at(b0 + 1);
        double w = f;
        // Within half a block of the ends one neighbour is undefined: the
        // line through the two nearest defined centres, extended.
        if (std::isnan(v0)) {
          v0 = v1;
          v1 = at(b0 + 2);
          w = f - 1.0;
        } else if (std::isnan(v1)) {
          v1 = v0;
          v0 = at(b0 - 1);
          w = f + 1.0;
        }
        out[i] = (1.0 - w) * v0 + w * v1;
      }
    }
  }
  if (params.hold_edges) {
    const auto first = std::find_if(out.begin(), out.end(), [](double v) { return !std::isnan(v); });
    if (first == out.end()) {
      // Shorter than the window: the plain mean is the best constant.
      double acc = 0.0;
      size_t cnt = 0;
      for (double v : x)
        if (!std::isnan(v)) acc += v, ++cnt;
      std::fill(out.begin(), out.end(), cnt > 0 ? acc / static_cast<double>(cnt) : kNaN);
    } else {
      std::fill(out.begin(), first, *first);
      const auto last = std::find_if(out.rbegin(), out.rend(), [](double v) { return !std::isnan(v); });
      std::fill(out.rbegin(), last, *last);
    }
  }
  return out;
}

double CausalTemperatureSmoother::update(double t_s, double temp_degC) {
  if (std::isnan(temp_degC)) return state_.started ? level() : kNaN;
  if (!state_.started) {
    state_.started = true;
    state_.first_t_s = state_.last_t_s = t_s;
    state_.s1 = state_.s2 = temp_degC;
    return temp_degC;
  }
  const double dt_s = std::max(0.0, t_s - state_.last_t_s);
  state_.last_t_s = std::max(state_.last_t_s, t_s);
  // alpha from the elapsed time, so the filter means the same at any rate.
  const double alpha = 1.0 - std::exp(-dt_s / params_.tau_s);
  state_.s1 += alpha * (temp_degC - state_.s1);
  state_.s2 += alpha * (state_.s1 - state_.s2);
  return level();
}

UnitSeries preprocess_unit(uint32_t serial, std::span<const protocol::RecordingRow> rows,
                           const PreprocessParams& params) {
  UnitSeries s;
  s.serial = serial;
  const size_t n = rows.size();
  s.accel_mps2.resize(n);
  s.gyro_radps.resize(n);
  s.temp_degC.resize(n);
  std::vector<uint32_t> counter(n);
  std::vector<int64_t> host(n);
  bool any_counter = false;
  for (size_t i = 0; i < n; ++i) {
    const auto& f = rows[i].frame;
    for (size_t a = 0; a < 3; ++a) {
      s.accel_mps2[i][a] = protocol::accel_raw_to_mps2(f.accel_raw[a]);
      s.gyro_radps[i][a] = protocol::gyro_raw_to_radps(f.gyro_raw[a]);
    }
    s.temp_degC[i] = corrected_temperature_degC(f.temp_raw);
    counter[i] = f.device_us;
    host[i] = rows[i].send_time_us;
    any_counter = any_counter || f.device_us != 0;
  }
  if (any_counter) {
    const auto us = unwrap_device_us(counter, host);
    s.t_s.resize(n);
    for (size_t i = 0; i < n; ++i) s.t_s[i] = static_cast<double>(us[i] - us[0]) * 1e-6;
  } else {
    s.t_s = manufactured_timestamps_s(host);
    s.timestamps_manufactured = true;
  }

  // Spikes per channel (design document 3.3.4: "sudden and implausibly large").
  const auto& sp = params.spikes;
  s.spikes_removed += remove_spikes(s.temp_degC, sp.temp_degC, sp.half_width);
  std::vector<double> ch(n);
  for (int kind = 0; kind < 2; ++kind) {
    auto& v3 = kind == 0 ? s.accel_mps2 : s.gyro_radps;
    const double thr = kind == 0 ? sp.accel_mps2 : sp.gyro_radps;
    for (size_t a = 0; a < 3; ++a) {
      for (size_t i = 0; i < n; ++i) ch[i] = v3[i][a];
      s.spikes_removed += remove_spikes(ch, thr, sp.half_width);
      for (size_t i = 0; i < n; ++i) v3[i][a] = ch[i];
    }
  }
  s.temp_smooth_degC = gaussian_smooth_zero_delay(s.temp_degC, params.smoothing);
  return s;
}

}  // namespace boomsense::calibration
