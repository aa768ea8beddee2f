// The simulator's sim.toml (sim/params.hpp) on arbitrary text.
// Properties:
//  * an error is one line naming the file, and its line (if any) exists;
//  * accepted parameters keep the ranges the simulator relies on: rates and
//    durations > 0 and finite, probabilities in [0, 1], counts whole numbers
//    in range, every parameter listed by describe_params() finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "boomsense/protocol/files.hpp"
#include "boomsense/sim/params.hpp"
#include "fuzz_support.hpp"

namespace bs = boomsense::sim;

namespace {

bool whole_in(double v, double lo, double hi) { return std::isfinite(v) && v == std::floor(v) && v >= lo && v <= hi; }
bool probability(double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; }
bool positive(double v) { return std::isfinite(v) && v > 0.0; }

void check_accepted(const bs::SimParams& p) {
  FUZZ_CHECK(positive(p.timing.sample_rate_hz), "timing.sample_rate_hz");
  FUZZ_CHECK(probability(p.timing.loss_probability), "timing.loss_probability");
  FUZZ_CHECK(probability(p.timing.burst_loss_probability), "timing.burst_loss_probability");
  FUZZ_CHECK(positive(p.timing.burst_duration_s), "timing.burst_duration_s");
  FUZZ_CHECK(whole_in(p.waves.components, 1, 64), "waves.components");
  FUZZ_CHECK(whole_in(p.impacts.series, 1, 1e6), "impacts.series");
  FUZZ_CHECK(whole_in(p.impacts.strikes_per_span, 1, 1e6), "impacts.strikes_per_span");
  FUZZ_CHECK(whole_in(p.impacts.baits_per_series, 0, 1e6), "impacts.baits_per_series");
  FUZZ_CHECK(whole_in(p.calibration.poses, 1, 99), "calibration.poses");
  // Every parameter within the limits its descriptor states (sim/params.cpp).
  FUZZ_CHECK(bs::limits_problem(p).empty(), "a parameter outside its limits");
  FUZZ_CHECK(positive(p.dataset.pose_s) && positive(p.dataset.cal_drive_s) && positive(p.dataset.eval_drive_s),
             "dataset durations");
  FUZZ_CHECK(positive(p.calibration.pose_duration_s), "calibration.pose_duration_s");
  FUZZ_CHECK(positive(p.can.rate_hz), "can.rate_hz");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return boomsense::fuzz::text_reader_target<boomsense::protocol::ParseError>("sim.toml", data, size,
                                                                              bs::parse_sim_params, check_accepted);
}
