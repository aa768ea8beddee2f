// A small synthetic boom for the impact tests, written from the travel and
// attenuation model of locator.hpp with its own numbers (not fitted to any
// crane): a strike at (span, position) reaches unit u after the spans'
// travel times plus the unit's latency, with an amplitude that falls by each
// span's attenuation; each unit rings at its own frequency. Raw samples
// (gravity, slow motion, noise and the ringing, three axes at 1 kHz) feed
// the detectors; events built straight from the model feed the locators.
#pragma once

#include <array>
#include <random>
#include <vector>

#include "boomsense/impacts/event.hpp"
#include "boomsense/impacts/locator.hpp"

namespace boomsense::impacts::testing {

struct SyntheticBoom {
  PerSpan travel_s{0.0030, 0.0050, 0.0030, 0.0050, 0.0030};
  PerUnit delay_s{0, 0.0004, -0.0003, 0.0002, 0.0005, 0};
  PerSpan attenuation{1.2, 1.5, 1.0, 1.5, 1.0};  // log units per span
  PerUnit coupling{0, 0.1, -0.2, 0.0, -0.8, -0.5};
  PerUnit ring_hz{110, 65, 150, 95, 80, 60};
  PerUnit noise_mps2{0.05, 0.05, 0.05, 0.05, 0.07, 0.12};
  PerUnit phase_s{0, 0.00031, 0.00057, 0.00012, 0.00083, 0.00044};  // each unit's own sample phase
  double sample_period_s = 0.001;
  double span2_scale = 1.0;  // the telescope: span 2's travel time over the nominal
  std::array<bool, kUnitCount> hears{true, true, true, true, true, true};

  double arrival_s(int span, double position, int unit, double t0) const;
  double amplitude(int span, double position, int unit, double strength) const;
};

struct Strike {
  int span = 1;
  double position = 0.5;
  double t_s = 1.0;
  double strength_mps2 = 30.0;
};

// Raw samples of all six units over [0, duration_s): gravity on z, optional
// slow motion (`motion_mps2` at `motion_hz` on x, the crane driving), white
// noise and the strikes' ringing. Samples go to `sink(UnitSample)` in time order.
template <typename Sink>
void run_samples(const SyntheticBoom& boom, const std::vector<Strike>& strikes, double duration_s, uint32_t seed,
                 Sink&& sink, double motion_mps2 = 0.0, double motion_hz = 1.5);

// An event as a perfect detector with Gaussian pick noise (sigma0 + c/snr)
// would report it; units below snr 3.5 do not detect.
ImpactEvent model_event(const SyntheticBoom& boom, const Strike& strike, std::mt19937& rng,
                        double pick_sigma_s = 0.0004);

// A calibration row: strikes along every span at the given positions,
// `series` rows, events from model_event.
std::vector<CalibrationStrike> calibration_row(const SyntheticBoom& boom, const std::vector<double>& positions,
                                               int series, uint32_t seed);

}  // namespace boomsense::impacts::testing

#include "synthetic_strikes_impl.hpp"
