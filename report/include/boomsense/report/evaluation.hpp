// Evaluation of the estimator's outputs against references, as the design
// document's results section does it (section 5):
//  - joint angles: error e = estimate - reference (eq. 7) over time, its
//    statistics and box plots (Figures 10-12), optionally per motion label;
//  - impacts: pairing with the reference strikes, the confusion matrix by span
//    (Table 3), location error in spans (Figures 13-14) and in metres along
//    the boom's centre line, misses and false detections.
// Pure functions of their arguments; times are UTC epoch seconds.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/timing/error_stats.hpp"

namespace boomsense::report {

using timing::ErrorStats;

// ---- joint angles ---------------------------------------------------------

struct AngleSample {
  double t_s = 0;
  double q2_deg = 0;  // lift
  double q3_deg = 0;  // transfer
};

struct AngleEvaluation {
  // Estimates that have a reference, in input order.
  std::vector<double> t_s, q2_est_deg, q3_est_deg, q2_ref_deg, q3_ref_deg, q2_err_deg, q3_err_deg;
  size_t without_reference = 0;  // estimates outside the reference's time range or in a gap
  ErrorStats q2, q3;
};

// The reference at each estimate's time by crane::JointReferenceSeries's
// rule (the same one `boomsense replay --can` uses for its statistics).
AngleEvaluation evaluate_angles(const std::vector<AngleSample>& estimates,
                                const crane::JointReferenceSeries& reference);

struct Label {
  double t_s = 0;  // start of the segment
  std::string motion;
};

struct LabelGroup {
  std::string motion;
  std::vector<double> q2_err_deg, q3_err_deg;
  ErrorStats q2, q3;
};

// Groups the errors by the label in force at each time (the last label
// starting at or before it; labels are sorted first). Groups come in order of
// first appearance; times before the first label go to "(unlabelled)".
std::vector<LabelGroup> group_by_label(const AngleEvaluation& eval, std::vector<Label> labels);

// ---- impacts --------------------------------------------------------------

struct ImpactEvent {  // one row of E.csv
  double t_s = 0;
  int primary_unit = 0;
  int span = 0;         // 1..5
  double position = 0;  // 0 at unit `span`, 1 at unit span+1
  double magnitude_mps2 = 0;
};

struct ReferenceStrike {  // one row of REF.csv
  double t_s = 0;
  int span = 0;
  double position = 0;
  int line = 0;  // in its file, for messages (0: not from a file)
};

struct TrueImpact {  // one row of the simulator's impacts_truth.csv
  double t_s = 0;
  std::string kind;
};

// Location along the boom in span units: 0 at unit 1, k at unit k+1, so
// span s at position p is (s - 1) + p (the thesis's "span" measure, 5.2).
inline double span_units(int span, double position) { return static_cast<double>(span - 1) + position; }

// Pairs each reference time with at most one event time within tolerance_s,
// one to one, the most pairs possible and, among those, the smallest sum of
// |dt|. Both inputs sorted ascending. Returns, per reference, the event index
// or -1. Times further apart than the tolerance never interact, so the
// matching is solved (dynamic programming) per cluster of nearby times.
std::vector<int> pair_by_time(const std::vector<double>& reference_s, const std::vector<double>& event_s,
                              double tolerance_s);

struct ImpactEvaluation {
  size_t strikes = 0, events = 0;
  size_t paired = 0;      // strikes with an event within tolerance
  size_t misses = 0;      // strikes without one
  size_t right_span = 0;  // paired with the estimated span equal to the reference's
  size_t other_true = 0;  // unpaired events within tolerance of a true non-reference impact
  size_t false_detections = 0;
  double duration_s = 0;
  double false_per_min = 0;
  double percent_right_span = 0;  // of paired strikes
  // confusion[ref_span - 1][est_span - 1] over paired strikes (Table 3).
  std::array<std::array<int, 5>, 5> confusion{};
  // Per paired strike, in reference order.
  std::vector<double> t_s, ref_units, est_units, err_units, err_m;
  double mae_units = 0, mean_err_units = 0, var_err_units = 0, mae_m = 0;
  ErrorStats abs_err_units;
  std::vector<int> event_of_strike;  // per strike: event index or -1
  std::vector<bool> event_false;     // per event: a false detection
};

// joints_at(t) gives the crane state at a strike (for metres along the
// centre line: crane::Kinematics::span_arc_m). `truth` may be empty; then any
// event not paired with a strike is false. duration_s is the observed time
// for the false-detection rate.
ImpactEvaluation evaluate_impacts(const std::vector<ReferenceStrike>& strikes, const std::vector<ImpactEvent>& events,
                                  const std::vector<TrueImpact>& truth, const crane::Kinematics& kinematics,
                                  const std::function<crane::JointState(double t_s)>& joints_at, double duration_s,
                                  double tolerance_s = 0.05);

}  // namespace boomsense::report
