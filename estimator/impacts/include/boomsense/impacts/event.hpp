// What an impact detector sees and what it reports, shared by the two
// detectors (ours: band_detector.hpp; the design document's: detector.hpp)
// and the locators.
//
// Units are numbered 1..6 from the tool to the chassis (INTERFACES section 4).
// Times are on the aligned (cabin) clock; no detector reads a clock.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace boomsense::impacts {

inline constexpr int kUnitCount = 6;
using PerUnit = std::array<double, kUnitCount>;

// One sample of one unit, as the pipeline has it after the IMU calibration
// and the attitude filter.
struct UnitSample {
  int unit = 0;                        // 1..6
  double t_s = 0;                      // aligned cabin time
  std::array<double, 3> accel_mps2{};  // calibrated specific force, sensor frame
  double transient_mps2 = 0;           // |a - g c3| from the attitude filter
};

// What one unit saw of one event.
struct UnitOnset {
  bool detected = false;
  double onset_s = 0;     // arrival time of the wave at this unit
  double crossing_s = 0;  // first sample above the unit's detection level (the design document's detection time)
  double peak_mps2 = 0;   // largest magnitude in the event window (the detector's own signal)
  double snr = 0;         // peak over the unit's noise level (band detector) or over tau (design document)
  double noise_mps2 = 0;  // the noise level the peak is compared with
};

struct ImpactEvent {
  double trigger_s = 0;       // first trigger (any unit)
  int primary_unit = 0;       // 1..6: the unit the wave reached first
  double time_s = 0;          // the primary unit's onset
  double magnitude_mps2 = 0;  // largest transient acceleration of the primary unit (design document 4.4.3)
  std::array<UnitOnset, kUnitCount> units{};
  int detected_count() const;
};

struct DetectorStats {
  uint64_t events = 0;
  uint64_t single_unit_discarded = 0;
  uint64_t duplicates_merged = 0;
  uint64_t samples_rejected = 0;  // NaN, unit out of range or out-of-order time
  uint64_t triggers = 0;
};

// What every detector remembers of its triggers: those of the events not
// closed yet (oldest first), the latest, and the newest sample's time.
struct TriggerMemory {
  std::vector<double> pending_triggers_s;
  double last_trigger_s = -1e300;
  double newest_s = -1e300;

  // Calls close(trigger_s) for the pending triggers whose window (the
  // trigger to `after_s` past it) is complete, oldest first: every unit
  // still streaming (a sample within stale_unit_s of now_s) has a sample
  // past its end, or max_wait_s have passed since its end (a lagging unit
  // must not hold the events back for ever).
  template <class Units, class Close>
  void close_complete(const Units& units, double now_s, double after_s, double stale_unit_s, double max_wait_s,
                      Close&& close) {
    while (!pending_triggers_s.empty()) {
      const double trigger_s = pending_triggers_s.front();
      const double window_end_s = trigger_s + after_s;
      bool all_in = true;
      for (const auto& u : units) {
        const bool streaming = u.size > 0 && u.last_t_s > now_s - stale_unit_s;
        if (streaming && u.last_t_s < window_end_s) all_in = false;
      }
      if (!all_in && now_s < window_end_s + max_wait_s) return;
      pending_triggers_s.erase(pending_triggers_s.begin());
      close(trigger_s);
    }
  }
  // The same for every pending trigger, complete or not (end of a recording).
  template <class Close>
  void close_all(Close&& close) {
    while (!pending_triggers_s.empty()) {
      const double trigger_s = pending_triggers_s.front();
      pending_triggers_s.erase(pending_triggers_s.begin());
      close(trigger_s);
    }
  }
};

// A detector's whole state: what it has seen (its Memory), the completed
// events not yet taken and its counters. Restored into a detector of the
// same params, it goes on bit-exactly.
template <typename Memory>
struct DetectorState {
  Memory memory;
  std::vector<ImpactEvent> events;
  DetectorStats stats;
};

// A detector: samples in (each unit in time order; units interleave in any
// order), completed events out. Purely reactive.
class EventDetector {
 public:
  virtual ~EventDetector() = default;
  virtual void push(const UnitSample& sample) = 0;
  // Closes every open event with what has arrived (end of a recording).
  virtual void flush() = 0;
  // Completed events, oldest first; the caller takes them.
  std::vector<ImpactEvent>& events() { return events_; }
  const DetectorStats& stats() const { return stats_; }

 protected:
  std::vector<ImpactEvent> events_;
  DetectorStats stats_;
};

}  // namespace boomsense::impacts
