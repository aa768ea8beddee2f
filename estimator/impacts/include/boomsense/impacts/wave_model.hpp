// The wave model (ours; locator.hpp gives its equations): its fit
// (wave_model_fit.cpp) apart from its run time (wave_model.cpp).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/impacts/locator_types.hpp"

namespace boomsense::impacts {

// Which evidence the wave model weighs.
struct WaveTerms {
  bool timing = true;
  bool amplitude = true;
  std::string name() const;  // e.g. "timing+amplitude"
};

// How the position within a span is finally given (chosen per span by the
// cross-validation, locator_selection.hpp):
//  - kModel: the travel/attenuation model's;
//  - kRegression: a ridge regression of the position on (t_k - t_k+1 in ms,
//    log A_k / A_k+1), fitted on the span's calibration strikes, where both
//    end units detect (else the model's);
//  - kMean: the mean calibration position of the span (where the units say
//    nothing about it, e.g. beyond unit 5 when unit 6 hears nothing).
enum class PositionMode { kModel, kRegression, kMean };

class WaveModel {
 public:
  struct Params {
    WaveTerms terms;
    double huber_k = 2.0;     // residuals beyond this many sigmas count linearly
    int grid_per_span = 100;  // positions tried per span
    double ridge = 1.0;       // regression ridge (on the feature scale: ms and log units)
    int min_regression_strikes = 4;
    int min_strikes = 8;
  };
  struct Fit {
    PerSpan travel_s{};         // T_j (span 2: at the calibration's extension)
    double span2_length_m = 0;  // span 2's length that travel_s[1] belongs to (0: not known, no ECU)
    PerUnit delay_s{};          // d_u (d_1 = 0)
    double snr_bias_s = 0;      // b
    double timing_sigma0_s = 0.0006, timing_sigma_snr_s = 0.008;  // s0, c
    PerSpan attenuation{};                                        // beta_j (log units per span)
    PerUnit coupling{};                                           // g_u (g_1 = 0)
    double amplitude_sigma = 0.3;
    std::array<std::array<double, 3>, kSpanCount> regression{};  // per span: w0 + w1 dt_ms + w2 log ratio
    std::array<bool, kSpanCount> regression_fitted{};
    PerSpan mean_position{};  // per span, over its calibration strikes
    std::array<bool, kSpanCount> mean_fitted{};
    std::array<PositionMode, kSpanCount> position_mode{};  // kModel unless set_position_mode
    double max_cost = 0;  // events above this cost per unit are rejected (0: none rejected)
    int strikes = 0;
    double timing_rms_s = 0, amplitude_rms = 0;  // in-sample residuals
  };

  // Throws std::runtime_error with fewer than min_strikes strikes seen by two
  // or more units.
  static WaveModel fit(const std::vector<CalibrationStrike>& strikes, const Params& params);

  // located is false when fewer than two units detected, the cost exceeds
  // max_cost, or the first unit is not at an end of the span found and heard
  // the event clearly (two sigmas) before both ends.
  ImpactLocation locate(const ImpactEvent& event, const LocatorContext& context = {}) const;
  // The position a mode gives for an event located on `span` (model_position if unavailable).
  double position_by(PositionMode mode, const ImpactEvent& event, int span, double model_position) const;

  // Span 2's travel time seen in an event that crossed span 2 whole (a strike
  // on span 1, or beyond unit 3 and heard by unit 2): nullopt otherwise.
  std::optional<double> span2_travel_observed(const ImpactEvent& event, const ImpactLocation& location) const;

  const Params& params() const { return params_; }
  const Fit& fit_result() const { return fit_; }
  void set_max_cost(double c) { fit_.max_cost = c; }
  void set_position_mode(int span, PositionMode mode) { fit_.position_mode[static_cast<size_t>(span - 1)] = mode; }

  void to_json(nlohmann::json& out) const;
  static WaveModel from_json(const nlohmann::json& in);

 private:
  double cost_at(const ImpactEvent& e, int span, double position, double span2_scale) const;
  Params params_;
  Fit fit_;
};

}  // namespace boomsense::impacts
