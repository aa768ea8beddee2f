// Device clock -> cabin clock alignment (issue 7; replaces the design
// document's linear stretch plus hand-edited offset file, section 3.3.5).
//
// Model: a unit's frame with device counter D (us) is received at host time
//   H = t + d,   t = o + (1 + s) D   (the sample's true cabin time),
// with unknown offset o, drift s (crystal error, tens of ppm, slowly varying
// with temperature) and a path delay d >= d_min (USB polling, server, network:
// jitter and bursts, never negative). So every point (D, H) lies on or above
// the line o + d_min + (1 + s) D, and the line is the lower envelope of the
// points: a minimum-delay estimator, insensitive to how large or how
// frequent the delays above the minimum are.
//
// Estimator (after Moon, Skelly, Towsley, "Estimation and removal of clock
// skew from network delay measurements", INFOCOM 1999): the line below all
// points that maximises the sum of (H - line), i.e. the line's height at the
// points' mean abscissa, subject to lying below every point. Its solution is
// the edge of the lower convex hull above the mean abscissa. For speed and
// to follow a drifting crystal, points are first reduced to the minimum-delay
// sample of each bin of bin_s seconds of device time, and the hull is fitted
// on the bins of the last window_s seconds.
//
// d_min itself is not observable from the pairs (it adds to the offset);
// min_delay_s subtracts a known or measured value. Units on the same path
// share it, so it never affects their alignment to each other.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "boomsense/timing/counter_unwrap.hpp"

namespace boomsense::timing {

struct ClockAlignerParams {
  double bin_s = 0.5;              // device-time bin holding one minimum-delay point [s]
  double window_s = 60.0;          // span of bins the envelope is fitted on [s]
  double min_delay_s = 0.0;        // constant path delay to subtract [s]
  double reset_threshold_s = 1.0;  // a sample this far below the envelope, or all samples this far
                                   // above it for reset_after_s, restarts the estimate (unit
                                   // power-cycled, host clock stepped) [s]
  double reset_after_s = 0.5;  // [s] (longer than any plausible delay burst: frames are dropped, not queued, upstream)
  double max_drift_ppm = 1000.0;  // slopes beyond this are clamped [ppm]
};

// r = a + b x: residual (host - device) against device time.
struct EnvelopeLine {
  double a_us = 0.0;   // residual at x = 0 [us]
  double b_ppm = 0.0;  // drift: us of residual per s of device time [ppm]
};

struct EnvelopePoint {
  double x_s = 0.0;   // device time since the segment's origin [s]
  double r_us = 0.0;  // host time - device time, relative to the origin [us]
};

// The line below every point that is highest at x_anchor_s (Moon et al. 1999:
// with x_anchor_s the mean abscissa, it minimises the sum of the points'
// heights above it). Points must be sorted by x_s and non-empty. With one
// point (or all at one abscissa) the slope is `fallback_b_ppm`. A slope beyond
// +-max_b_ppm is clamped and the line lowered to stay below every point.
EnvelopeLine fit_lower_envelope(std::span<const EnvelopePoint> points, double x_anchor_s, double fallback_b_ppm,
                                double max_b_ppm);

struct ClockEstimate {
  double drift_ppm = 0.0;  // device clock runs slow by this (cabin = (1 + drift) device)
  size_t bins = 0;         // bins the current fit rests on
  bool converged = false;  // at least two closed bins
};

// What a ClockAligner has learnt (its params apart): save it and restore it
// into an aligner of the same params to go on bit-exactly.
struct ClockAlignerState {
  CounterUnwrapper unwrap;  // a value without params: its state is itself
  bool started = false;
  int64_t origin_device_us = 0;
  int64_t origin_host_us = 0;
  int64_t current_bin = 0;
  bool bin_open = false;
  EnvelopePoint bin_min{};  // minimum-delay point of the open bin
  std::deque<EnvelopePoint> bins;
  EnvelopeLine line{};
  bool have_fit = false;
  double above_since_s = -1.0;  // device time since all samples are far above the line
  uint64_t resets = 0;
  uint64_t samples = 0;
  double min_delay_s = 0.0;  // the path delay set_min_delay_s gave (a measurement, not a setting)
};

// Online (causal): each sample is mapped with what is known when it arrives.
class ClockAligner {
 public:
  explicit ClockAligner(ClockAlignerParams params = {});

  // Feeds one (device counter, host receive time) pair in arrival order and
  // returns the sample's estimated cabin-clock time [us since the epoch].
  int64_t push(uint32_t device_us, int64_t recv_us);

  // Cabin time of a device counter value under the current estimate (no update).
  int64_t map(uint32_t device_us) const;

  ClockEstimate estimate() const;
  // The path's minimum delay, e.g. as the client measured it later in a
  // recording (`# path` lines): later samples are mapped that much earlier.
  void set_min_delay_s(double min_delay_s) { params_.min_delay_s = state_.min_delay_s = min_delay_s; }
  uint64_t resets() const { return state_.resets; }
  uint64_t samples() const { return state_.samples; }
  const ClockAlignerState& state() const { return state_; }
  void set_state(const ClockAlignerState& state) {
    state_ = state;
    params_.min_delay_s = state.min_delay_s;
  }
  const ClockAlignerParams& params() const { return params_; }

 private:
  void restart(int64_t device_ext_us, int64_t recv_us);
  void close_bin();
  double line_at(double x_s) const { return state_.line.a_us + state_.line.b_ppm * x_s; }
  int64_t to_cabin(int64_t device_ext_us) const;

  ClockAlignerParams params_;
  int64_t bin_us_ = 500000;  // params_.bin_s in us
  ClockAlignerState state_;
};

// Offline (two passes, for replay): the same envelope, but each bin's line is
// fitted on the window centred on it, so no sample is extrapolated. Takes one
// unit's samples in arrival order; returns their cabin times [us]. Restarts
// (power cycles) are detected as online and split the fit.
std::vector<int64_t> align_offline(std::span<const uint32_t> device_us, std::span<const int64_t> recv_us,
                                   const ClockAlignerParams& params = {}, uint64_t* resets = nullptr);

}  // namespace boomsense::timing
