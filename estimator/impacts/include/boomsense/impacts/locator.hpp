// Impact location along the boom from what each unit saw of an event.
//
// Spans and positions follow INTERFACES section 4: span k lies between unit
// k and k+1; position runs from 0 at unit k to 1 at unit k+1 along the centre
// line. Every locator here works in (span, position), never in metres, so
// an error in the tables' distances (a clamp not where the drawing says, the
// real length of the tool's pole) cannot bias it; only span 2, the
// telescope, changes length while the crane works (WaveModel::span2_scale).
//
//  - DesignDocumentLocator: section 4.4.2 as written: the hand-tuned side
//    rules per primary unit, then a line from the time difference (primary ->
//    neighbour on that side) to the position, one line per (primary, side).
//  - WaveModel (ours): a strike at (k, p) reaches unit u at
//        t_u = t0 + sum_j c_j(k, p, u) T_j + d_u + b / snr_u + e_u
//    where c_j is the share of span j on the path (p or 1 - p for the struck
//    span, 1 for each span crossed whole), T_j the span's travel time, d_u the
//    unit's latency (its clock's error, its mounting), b / snr_u the lateness
//    of a pick on a weak signal, and e_u ~ N(0, s0^2 + (c / snr_u)^2). Its
//    peak obeys
//        log A_u = log S + g_u - sum_j c_j(k, p, u) beta_j + n_u
//    with g_u the unit's coupling, beta_j the span's attenuation and n_u ~
//    N(0, sigma_a^2). Both are linear in their unknowns given (k, p), so the
//    calibration strikes (known (k, p)) fit them by iteratively reweighted
//    least squares; an event is located by the (k, p) that minimises the
//    Huber cost of both residual sets with t0 and log S eliminated. Optionally
//    the position within the chosen span is then refined by a ridge
//    regression on (t_k - t_k+1, log A_k / A_k+1) fitted per span: near the
//    tool's pivot and beyond unit 5 (where unit 6, on the chassis, hears
//    nothing) the travel model's uniform-wave assumption is weakest.
//  Which of these (and which terms) a crane gets is decided by leave-one-
//  series-out cross-validation over its calibration strikes
//  (locator_selection.hpp).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/impacts/event.hpp"

namespace boomsense::impacts {

inline constexpr int kSpanCount = kUnitCount - 1;
using PerSpan = std::array<double, kSpanCount>;

// Arc length of each unit along the boom centre line from unit 1 (m),
// strictly increasing from unit 1 to unit 6 (for reporting positions in
// metres and in the base frame).
struct BoomArc {
  PerUnit unit_arc_m{};
  double span_length_m(int span) const;            // span 1..5
  double arc_of(int span, double position) const;  // -> arc (m)
  void span_of(double arc_m, int& span, double& position) const;
};

struct ImpactLocation {
  bool located = false;       // false: rejected (not an impact) or not locatable
  int span = 0;               // 1..5
  double position = 0;        // 0..1 within the span
  double cost = 0;            // WaveModel: Huber cost per detecting unit at the solution (1 is one sigma)
  double model_position = 0;  // WaveModel: the position the travel/attenuation model gave, before refinement
};

// What a locator knows of the crane at the event beyond the event itself.
struct LocatorContext {
  double span2_scale = 1.0;  // span 2's travel time over the calibration's (the telescope's extension)
};

// A calibration strike: an event paired with the reference (span, position).
struct CalibrationStrike {
  ImpactEvent event;
  int span = 0;
  double position = 0;
  int series = 0;             // strikes of one series share the crane's pose (leave-one-series-out)
  double span2_length_m = 0;  // span 2's length from the ECU's extension; 0: not known
};

class DesignDocumentLocator {
 public:
  // Throws std::runtime_error when no (primary unit, side) has two strikes.
  static DesignDocumentLocator fit(const std::vector<CalibrationStrike>& strikes);
  ImpactLocation locate(const ImpactEvent& event) const;
  // Side decision of section 4.4.2: the span for the event's primary unit.
  static int decide_span(const ImpactEvent& event);

  void to_json(nlohmann::json& out) const;
  static DesignDocumentLocator from_json(const nlohmann::json& in);

 private:
  struct Line {
    bool fitted = false;
    double offset = 0, slope_per_s = 0;  // position = offset + slope * dt
    double max_dt_s = 0;                 // largest calibration dt (for a missing neighbour)
    int count = 0;
  };
  // [primary unit 1..6][side: 0 tip, 1 base]
  std::array<std::array<Line, 2>, kUnitCount> lines_{};
};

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

// Coefficients c_j(k, p, u) of the travel model: the share of span j on the
// path from (k, p) to unit u (exposed for the tests).
PerSpan path_shares(int span, double position, int unit);

// Tracks span 2's travel time (the telescope's extension) from the events
// that cross span 2 whole; its scale goes into LocatorContext. Without such
// events it stays at the calibration's (1).
class Span2Tracker {
 public:
  explicit Span2Tracker(double reference_travel_s = 0, int window = 5);
  void observe(double travel_s);
  double scale() const;
  int observations() const { return count_; }

 private:
  double reference_s_;
  int window_;
  std::vector<double> recent_;
  int count_ = 0;
};

}  // namespace boomsense::impacts
