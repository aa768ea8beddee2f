// Preprocessing of IMU recordings (design document section 3.3.4):
// split by serial, SI scaling, temperature overflow correction, spike
// removal, zero-delay Gaussian temperature smoothing (and a causal version
// for live use), unwrapping of the 32-bit microsecond counter, manufactured
// timestamps. I/O-free: rows in, series out; time is always an argument.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "boomsense/protocol/recording.hpp"

namespace boomsense::calibration {

using Vec3 = std::array<double, 3>;

// One unit's samples in SI units, in arrival order.
struct UnitSeries {
  uint32_t serial = 0;
  std::vector<double> t_s;               // device time (unwrapped counter), s from the first sample
  std::vector<Vec3> accel_mps2;          // scaled only (not calibrated)
  std::vector<Vec3> gyro_radps;          // scaled only (not calibrated)
  std::vector<double> temp_degC;         // overflow-corrected, spikes removed
  std::vector<double> temp_smooth_degC;  // zero-delay Gaussian; NaN where the window does not fit
  bool timestamps_manufactured = false;  // no usable counter: spread over the server times
  size_t spikes_removed = 0;             // samples replaced, all channels together

  size_t size() const { return t_s.size(); }
};

// Rows of each serial, arrival order kept (section 3.3.4, "data splitter").
std::map<uint32_t, std::vector<protocol::RecordingRow>> split_by_serial(std::span<const protocol::RecordingRow> rows);

// Temperature with integer overflow/underflow of old clients undone: a raw
// value that maps outside [min_degC, max_degC] is shifted by whole multiples
// of 65536 LSB (192.75 degC) into the range when that is possible.
double corrected_temperature_degC(int32_t temp_raw, double min_degC = -45.0, double max_degC = 90.0);

// Unwraps the 32-bit microsecond counter across any number of wraps: every
// step adds (counter[i] - counter[i-1]) mod 2^32. When host times (any clock,
// microseconds) are given, a gap longer than one counter period is resolved
// by adding the whole periods the host clock says have passed.
std::vector<int64_t> unwrap_device_us(std::span<const uint32_t> counter_us, std::span<const int64_t> host_time_us = {});

// Timestamps for a recording without a counter (design document 3.3.4): the
// first and last equal the first and last server times, the rest evenly
// spread between them. Seconds relative to the first server time.
std::vector<double> manufactured_timestamps_s(std::span<const int64_t> send_time_us);

// Spike removal: a sample farther than `threshold` from the median of its
// 2*half_width+1 neighbours is replaced by that median. Returns the number of
// samples replaced. Thresholds are in the channel's unit.
struct SpikeParams {
  size_t half_width = 2;           // 5-sample median: removes spikes of 1-2 samples
  double temp_degC = 1.0;          // the die temperature cannot jump 1 degC in 2 ms
  double accel_mps2 = 4.0 * 9.81;  // implausible even for an impact spike of 2 samples
  double gyro_radps = 5.0;         // ~290 deg/s in one or two samples
};
size_t remove_spikes(std::vector<double>& x, double threshold, size_t half_width);

// Zero-delay Gaussian smoothing (design document 3.3.4): window of
// `window_samples` (odd), sigma = window / 8, centred, so a linear ramp passes
// unchanged; NaN where the window does not fit inside the series. Long windows
// are evaluated on block means (blocks of window/200 samples) and
// interpolated back: on a noisy random walk the error against the direct
// convolution is under 2e-4 degC (windows 4001 and 20001; the test asserts
// 1e-3), far under the 1/340 degC resolution of the sensor.
struct SmoothingParams {
  // 2 s at 1 kHz. The design document's 20001 samples (20 s) suit a slow
  // soak; in a 60 s pose that warms by 0.6 degC/s it drops the first and last
  // 10 s, a third of the data and the very temperatures (the coldest and
  // hottest) that bound the calibrated range, so the crane's working
  // temperatures fell outside it and the biases were extrapolated. The
  // sensor's temperature noise needs no more than 2 s.
  size_t window_samples = 2001;
  bool hold_edges = false;  // true: the edges take the nearest defined value instead of NaN
};
std::vector<double> gaussian_smooth_zero_delay(std::span<const double> x, const SmoothingParams& params);

// The same by direct convolution, O(N * window): reference for tests.
std::vector<double> gaussian_smooth_direct(std::span<const double> x, size_t window_samples);

// Causal temperature smoother for live use: Brown's double exponential
// smoothing with time constant tau_s (level = 2 S1 - S2), which, unlike a
// plain low-pass, follows a linear ramp without lag, as the zero-delay
// Gaussian does; a curving temperature still lags slightly. Time is an
// argument (alpha from the elapsed time, so the same at any sample rate).
class CausalTemperatureSmoother {
 public:
  struct Params {
    double tau_s = 2.0;  // of the order of the offline Gaussian's sigma (2.5 s at 1 kHz)
  };
  struct State {
    bool started = false;
    double first_t_s = 0.0;
    double last_t_s = 0.0;
    double s1 = 0.0;  // the two cascaded low-passes (level 2 s1 - s2: no lag on a ramp)
    double s2 = 0.0;
  };
  CausalTemperatureSmoother() = default;
  explicit CausalTemperatureSmoother(Params params) : params_(params) {}

  // Feeds one sample; returns the smoothed temperature. NaN input is ignored
  // (the last value is returned).
  double update(double t_s, double temp_degC);
  double value() const { return level(); }
  // True once 3 time constants of data have been seen.
  bool settled() const { return state_.started && (state_.last_t_s - state_.first_t_s) >= 3.0 * params_.tau_s; }
  void reset() { state_.started = false; }
  const State& state() const { return state_; }
  void set_state(const State& state) { state_ = state; }

 private:
  double level() const { return 2.0 * state_.s1 - state_.s2; }
  Params params_{};
  State state_{};
};

struct PreprocessParams {
  SpikeParams spikes{};
  SmoothingParams smoothing{};
};

// Full chain for one unit's rows (already split): SI scaling via the
// protocol's conversions, overflow correction, spike removal, smoothing,
// counter unwrap (or manufactured timestamps when every counter is 0).
UnitSeries preprocess_unit(uint32_t serial, std::span<const protocol::RecordingRow> rows,
                           const PreprocessParams& params = {});

}  // namespace boomsense::calibration
