// The design document's impact detector (section 4.4.1 and equation 10), kept
// as the reference method: `calib impacts --method design-document` and the
// design-document pipeline of the benchmarks use it. Ours is BandDetector
// (band_detector.hpp).
//
// An event opens when one unit's transient-acceleration magnitude (from the
// attitude filter) rises through its trigger threshold (2.5 m/s^2; 1.5625
// m/s^2 for unit 5, whose mounting damps boom vibration). It is closed once
// every unit that streams has delivered samples up to the end of the event
// window (or a maximum wait has passed, so a unit that drops out delays
// nothing for long). The window spans W = 0.2667 s (the design document's 20
// laser-scanner samples at 75 Hz), its first third before the trigger. Each
// unit's detection time is the first sample whose magnitude exceeds
//   tau = max(mean(m_pre) + 3 sigma(m_pre) + 0.5 m/s^2, tau_min)     (eq. 10)
// with the statistics over the first third of the window (tau_min 2.6 m/s^2;
// 3.0 for unit 5). Events seen by one unit only are discarded.
#pragma once

#include <cstddef>
#include <vector>

#include "boomsense/impacts/event.hpp"

namespace boomsense::impacts {

struct DesignDocumentDetectorParams {
  PerUnit trigger_threshold_mps2 = {2.5, 2.5, 2.5, 2.5, 1.5625, 2.5};
  PerUnit tau_min_mps2 = {2.6, 2.6, 2.6, 2.6, 3.0, 2.6};
  double tau_margin_mps2 = 0.5;     // eq. 10 constant
  double tau_sigma_factor = 3.0;    // eq. 10: mean + 3 sigma
  double window_s = 0.2667;         // whole event window
  double pre_fraction = 1.0 / 3.0;  // part of the window before the trigger
  double onset_range_s = 0.03;      // detections are searched within +-this of the trigger
  double merge_s = 0.03;            // triggers closer than this to the previous one are the same event
  double warmup_s = 1.0;            // a unit's first seconds (filter converging) never trigger
  double max_wait_s = 0.5;          // how long past the window end a lagging unit is awaited
  double stale_unit_s = 1.0;        // a unit silent this long is not awaited at all
  int min_units = 2;                // events seen by one unit only are discarded
  double buffer_s = 1.0;            // history kept per unit (must exceed window_s)
};

class DesignDocumentDetector final : public EventDetector {
 public:
  explicit DesignDocumentDetector(const DesignDocumentDetectorParams& params = {});
  void push(const UnitSample& sample) override;
  void flush() override;
  const DesignDocumentDetectorParams& params() const { return params_; }

 private:
  struct Sample {
    double t_s;
    double m_mps2;
  };
  struct Ring {
    std::vector<Sample> data;
    size_t head = 0;  // index of the oldest
    size_t size = 0;
    double last_t_s = -1e300;
    double first_t_s = -1e300;
    double previous_mps2 = 0;
    const Sample& at(size_t i) const { return data[(head + i) % data.size()]; }
  };

  // What the detector has seen (its params apart).
  struct Memory : TriggerMemory {
    std::array<Ring, kUnitCount> rings;
  };

 public:
  using State = DetectorState<Memory>;
  State state() const;
  // Throws std::invalid_argument for a state of other params (ring sizes).
  void set_state(const State& state);

 private:
  void maybe_close(double now_s);
  void close_event(double trigger_s);
  UnitOnset analyse_unit(int index, double trigger_s) const;

  DesignDocumentDetectorParams params_;
  Memory memory_;
};

}  // namespace boomsense::impacts
