// The locator a crane gets, chosen by leave-one-series-out cross-validation
// over its own calibration strikes (issue "Pose and impacts on a crane the
// project did not build"): each candidate is fitted on every series but one
// and scored on the strikes of the one left out, in time order and with the
// span-2 tracker running as it would live; the candidate that puts the most
// held-out strikes on the right span wins, ties go to the smaller mean
// absolute error and then to the simpler candidate. The design document's
// rules are one candidate. The chosen wave model's rejection limit comes from
// the same held-out strikes (costs of strikes it never saw).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <optional>
#include <string>
#include <vector>

#include "boomsense/impacts/locator.hpp"

namespace boomsense::impacts {

enum class LocatorKind { kDesignDocument, kWave };

struct LocatorCandidate {
  LocatorKind kind = LocatorKind::kWave;
  WaveTerms terms;
  std::string name() const;  // "design-document" or "wave:" + terms
};

// The calibrated locator the pipeline runs.
class ImpactLocator {
 public:
  ImpactLocator() = default;
  ImpactLocator(LocatorKind kind, std::optional<DesignDocumentLocator> design_document, std::optional<WaveModel> wave);
  LocatorKind kind() const { return kind_; }
  const std::optional<DesignDocumentLocator>& design_document() const { return design_document_; }
  const std::optional<WaveModel>& wave() const { return wave_; }
  ImpactLocation locate(const ImpactEvent& event, const LocatorContext& context) const;
  // Span 2's reference travel time (0 without a wave model).
  double span2_reference_s() const { return wave_ ? wave_->fit_result().travel_s[1] : 0.0; }
  std::optional<double> span2_travel_observed(const ImpactEvent& event, const ImpactLocation& location) const;

 private:
  LocatorKind kind_ = LocatorKind::kWave;
  std::optional<DesignDocumentLocator> design_document_;
  std::optional<WaveModel> wave_;
};

struct CandidateScore {
  LocatorCandidate candidate;
  int strikes = 0;  // held-out strikes scored
  int right_span = 0;
  int rejected = 0;     // held out, but not located
  double mae_span = 0;  // mean |(span - 1 + position) error| over the located
  bool failed = false;  // the candidate could not be fitted on some fold
  std::string failure;
};

struct LocatorSelection {
  ImpactLocator locator;
  LocatorCandidate chosen;
  std::vector<CandidateScore> scores;
  int series = 0;
  double max_cost = 0;
  std::array<PositionMode, kSpanCount> position_mode{};
  std::array<std::array<double, 3>, kSpanCount> position_error{};  // held-out MAE per span: model, regression, mean
  std::string reason;                                              // one line: why this candidate
};

struct SelectionParams {
  std::vector<LocatorCandidate> candidates = default_candidates();
  WaveModel::Params wave;        // terms are overridden per candidate
  double max_cost_factor = 3.0;  // rejection limit: this times the held-out 95th percentile cost ...
  double min_max_cost = 2.0;     // ... and never below this (per unit, 1 = one sigma)
  static std::vector<LocatorCandidate> default_candidates();
};

// Throws std::runtime_error when no candidate can be fitted on all strikes,
// or when the strikes form fewer than 2 series.
LocatorSelection select_locator(const std::vector<CalibrationStrike>& strikes, const SelectionParams& params = {});

// Series from reference strike times (in time order): a gap longer than
// `gap_factor` times the median gap starts a new series; with fewer than 3
// series the strikes are cut into 4 contiguous blocks instead.
std::vector<int> series_from_times(const std::vector<double>& times_s, double gap_factor = 2.5);

void to_json(nlohmann::json& out, const ImpactLocator& locator);
ImpactLocator impact_locator_from_json(const nlohmann::json& in);
std::string to_string(LocatorKind kind);

}  // namespace boomsense::impacts
