// Our impact detector: vibration in a band above the crane's motion, judged
// against each unit's own noise floor, with arrival times picked by the
// Akaike information criterion.
//
// Why not the design document's thresholds (detector.hpp): its fixed 2.5
// m/s^2 on the attitude filter's transient acceleration fires on every valve
// closure and tool swing (they are transient accelerations too) and misses
// the strikes whose waves reach the far units weaker than that. The crane's
// motion, the hydraulics' shudder and the tool's sway live below about 20 Hz;
// a strike rings the boom and each unit's mounting at 50-400 Hz. So:
//
//  1. Each unit's calibrated acceleration (three axes) passes a 4th-order
//     Butterworth high-pass (highpass_hz); m = |a_hp| is the vibration
//     magnitude. The filter starts in its steady state (no step response).
//  2. The unit's noise floor n is a running RMS of m (time constant
//     floor_tau_s) in which a sample counts at most floor_clamp * n, so an
//     event barely lifts it while a change of motion or engine speed moves it
//     within seconds: thresholds are relative to the unit and to the moment.
//  3. A trigger is a sample with m > trigger_snr * n that also rises above
//     rise_ratio times the RMS of the 55 ms before it (the long ring-down of
//     an earlier strike never rises like that, so it never re-triggers).
//  4. Every unit then takes part when, within [-search_before_s,
//     +search_after_s] of the trigger, its m exceeds participate_snr times its
//     own floor (and its recent background). Its arrival time is the AIC pick
//     (Maeda 1985: the split of the energy sequence m^2 into two stationary
//     segments with the least Akaike criterion) over the aic_window_s before
//     the crossing; its peak is the largest m over peak_window_s after it.
//  5. Events with fewer than min_units taking part are discarded (section
//     4.4.1's rule); an event whose onsets repeat the previous one's is merged,
//     and so is an aftershock: within aftershock_s of an event, one that no
//     unit hears at aftershock_ratio of that event's peak there or more (the
//     tool bouncing, a cylinder knocking after a hard strike, the ring-down
//     beating): a second strike that soon and that much weaker is lost.
//
// The thresholds are statistical, not fitted: with Gaussian noise the
// magnitude of three axes over its RMS exceeds 3.5 with probability ~1e-5
// per sample and 6 with ~1e-12, so a quiet unit takes part falsely in fewer
// than 1 event in 100 and triggers falsely less than once a year. Real floors
// are not Gaussian; that is what the rise test and min_units are for.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "boomsense/impacts/event.hpp"

namespace boomsense::impacts {

struct BandDetectorParams {
  double sample_rate_hz = 1000.0;      // the units' output rate as the firmware configures the MPU-6050
  double highpass_hz = 40.0;           // above crane motion and hydraulics (< 20 Hz), below mount resonances
  double floor_tau_s = 5.0;            // noise-floor time constant
  double floor_clamp = 3.0;            // a sample counts at most this many floors in the floor's update
  double trigger_snr = 6.0;            // m over the floor that opens an event
  double rise_ratio = 3.0;             // ... and over the RMS of the preceding background window
  double background_window_s = 0.055;  // that window: [t - 0.06 s, t - 0.005 s]
  double background_gap_s = 0.005;
  double participate_snr = 3.5;     // m over the floor that makes a unit take part
  double search_before_s = 0.04;    // a unit's crossing is searched from this before the trigger ...
  double search_after_s = 0.05;     // ... to this after it (wave travel along the boom plus clock error)
  double aic_window_s = 0.04;       // the AIC pick looks this far back from the crossing
  double aic_after_s = 0.004;       // ... and this far after it
  double peak_window_s = 0.025;     // the peak is the largest m this long after the crossing
  double magnitude_window_s = 0.1;  // the primary unit's largest transient over this after its onset
  double merge_s = 0.1;             // triggers this close to an open event's trigger belong to it
  double duplicate_s = 0.005;       // an event whose onset repeats the previous one's within this is merged
  double aftershock_s = 1.0;        // within this of an event ...
  double aftershock_ratio = 0.25;   // ... one below this share of its peak at every unit is merged
  double warmup_s = 1.0;            // a unit's floor settles this long before it may trigger (1000 samples)
  double gap_s = 0.1;               // a step longer than this restarts the unit's filter ...
  double settle_s = 0.2;            // ... and the unit does not trigger for this long after
  double max_wait_s = 0.5;          // how long past the window a lagging unit is awaited
  double stale_unit_s = 1.0;        // a unit silent this long is not awaited at all
  int min_units = 2;
  double buffer_s = 1.0;  // history kept per unit
};

class BandDetector final : public EventDetector {
 public:
  explicit BandDetector(const BandDetectorParams& params = {});
  void push(const UnitSample& sample) override;
  void flush() override;
  const BandDetectorParams& params() const { return params_; }
  // The unit's current noise floor (m/s^2), 0 before its first sample.
  double noise_floor_mps2(int unit) const;

 private:
  struct Biquad {  // transposed direct form II, one axis
    double s1 = 0, s2 = 0;
  };
  struct Sample {
    double t_s;
    double e_m2ps4;     // m^2
    double floor_mps2;  // the floor when this sample arrived
    double transient_mps2;
  };
  struct Unit {
    std::vector<Sample> ring;
    size_t head = 0, size = 0;
    std::array<std::array<Biquad, 2>, 3> hp{};  // [axis][section]
    bool started = false;
    double first_t_s = 0, last_t_s = -1e300, settled_after_s = 0;
    double floor2 = 0;      // floor^2
    double warmup_sum = 0;  // sum of m^2 during warm-up
    long warmup_n = 0;
    const Sample& at(size_t i) const { return ring[(head + i) % ring.size()]; }
  };

  // What the detector has seen (its params apart).
  struct Memory : TriggerMemory {
    std::array<Unit, kUnitCount> units;
    double last_event_onset_s = -1e300;
    PerUnit last_event_peak_mps2{};
  };

 public:
  using State = DetectorState<Memory>;
  State state() const;
  // Throws std::invalid_argument for a state of other params (ring sizes).
  void set_state(const State& state);

 private:
  double highpass(Unit& u, size_t axis, double x) const;
  void reset_filter(Unit& u, const std::array<double, 3>& accel) const;
  double background_rms(const Unit& u, size_t index) const;
  void maybe_close(double now_s);
  void close_event(double trigger_s);
  UnitOnset analyse_unit(const Unit& u, double trigger_s) const;

  BandDetectorParams params_;
  // High-pass sections: b0, b1, b2, a1, a2 for each of two sections.
  std::array<std::array<double, 5>, 2> coeff_{};
  Memory memory_;
};

}  // namespace boomsense::impacts
