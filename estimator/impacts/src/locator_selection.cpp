#include "boomsense/impacts/locator_selection.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <stdexcept>

namespace boomsense::impacts {

std::string to_string(LocatorKind kind) { return kind == LocatorKind::kDesignDocument ? "design-document" : "wave"; }

std::string LocatorCandidate::name() const {
  return kind == LocatorKind::kDesignDocument ? "design-document" : "wave:" + terms.name();
}

std::vector<LocatorCandidate> SelectionParams::default_candidates() {
  // In order of simplicity: a tie goes to the earlier one.
  std::vector<LocatorCandidate> c;
  c.push_back({LocatorKind::kDesignDocument, {}});
  c.push_back({LocatorKind::kWave, {true, false}});
  c.push_back({LocatorKind::kWave, {true, true}});
  return c;
}

ImpactLocator::ImpactLocator(LocatorKind kind, std::optional<DesignDocumentLocator> design_document,
                             std::optional<WaveModel> wave)
    : kind_(kind), design_document_(std::move(design_document)), wave_(std::move(wave)) {
  if (kind_ == LocatorKind::kDesignDocument && !design_document_)
    throw std::invalid_argument("impact locator: design-document chosen without its fit");
  if (kind_ == LocatorKind::kWave && !wave_) throw std::invalid_argument("impact locator: wave chosen without its fit");
}

ImpactLocation ImpactLocator::locate(const ImpactEvent& event, const LocatorContext& context) const {
  if (kind_ == LocatorKind::kDesignDocument) return design_document_->locate(event);
  return wave_->locate(event, context);
}

std::optional<double> ImpactLocator::span2_travel_observed(const ImpactEvent& event,
                                                           const ImpactLocation& location) const {
  if (!wave_) return std::nullopt;
  return wave_->span2_travel_observed(event, location);
}

std::vector<int> series_from_times(const std::vector<double>& times_s, double gap_factor) {
  std::vector<int> series(times_s.size(), 0);
  if (times_s.size() < 2) return series;
  std::vector<double> gaps;
  for (size_t i = 1; i < times_s.size(); ++i) gaps.push_back(times_s[i] - times_s[i - 1]);
  std::vector<double> sorted = gaps;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double med = sorted[sorted.size() / 2];
  for (size_t i = 1; i < times_s.size(); ++i) series[i] = series[i - 1] + (gaps[i - 1] > gap_factor * med ? 1 : 0);
  if (series.back() + 1 >= 3) return series;
  // Too few natural series: four contiguous blocks.
  const size_t n = times_s.size();
  for (size_t i = 0; i < n; ++i) series[i] = static_cast<int>(std::min<size_t>(3, i * 4 / n));
  return series;
}

namespace {

struct Fitted {
  std::optional<DesignDocumentLocator> dd;
  std::optional<WaveModel> wave;
};

Fitted fit_candidate(const LocatorCandidate& c, const std::vector<CalibrationStrike>& train,
                     const SelectionParams& params) {
  Fitted f;
  if (c.kind == LocatorKind::kDesignDocument) {
    f.dd = DesignDocumentLocator::fit(train);
  } else {
    WaveModel::Params wp = params.wave;
    wp.terms = c.terms;
    f.wave = WaveModel::fit(train, wp);
  }
  return f;
}

// Locates held-out strikes in time order, the span-2 tracker running as live.
// Held-out position errors (in spans along the boom) of the strikes located
// on each span, for each position mode.
struct ModeErrors {
  std::array<std::array<double, 3>, kSpanCount> sum{};
  std::array<int, kSpanCount> count{};
};

void score_fold(const LocatorCandidate& c, const Fitted& f, std::vector<const CalibrationStrike*> test,
                CandidateScore& score, std::vector<double>& costs, ModeErrors& modes) {
  std::sort(test.begin(), test.end(),
            [](const CalibrationStrike* a, const CalibrationStrike* b) { return a->event.time_s < b->event.time_s; });
  Span2Tracker tracker(f.wave ? f.wave->fit_result().travel_s[1] : 0.0);
  for (const CalibrationStrike* s : test) {
    ImpactLocation loc;
    if (c.kind == LocatorKind::kDesignDocument) {
      loc = f.dd->locate(s->event);
    } else {
      LocatorContext ctx;
      const double ref_length = f.wave->fit_result().span2_length_m;
      ctx.span2_scale = s->span2_length_m > 0 && ref_length > 0 ? s->span2_length_m / ref_length : tracker.scale();
      loc = f.wave->locate(s->event, ctx);
      costs.push_back(loc.cost);
      if (auto t2 = f.wave->span2_travel_observed(s->event, loc)) tracker.observe(*t2);
    }
    ++score.strikes;
    if (!loc.located) {
      ++score.rejected;
      continue;
    }
    score.right_span += loc.span == s->span ? 1 : 0;
    if (f.wave) {
      // Every strike located on a span counts for that span's position mode,
      // a wrong span too (its error along the boom): a mode that moves the
      // strikes of a neighbouring span's edge into the middle is penalised.
      const auto k = static_cast<size_t>(loc.span - 1);
      const PositionMode all[3] = {PositionMode::kModel, PositionMode::kRegression, PositionMode::kMean};
      for (size_t m = 0; m < 3; ++m) {
        const double p = f.wave->position_by(all[m], s->event, loc.span, loc.model_position);
        modes.sum[k][m] += std::abs((loc.span - 1 + p) - (s->span - 1 + s->position));
      }
      ++modes.count[k];
    }
    score.mae_span += std::abs((loc.span - 1 + loc.position) - (s->span - 1 + s->position));
  }
}

}  // namespace

LocatorSelection select_locator(const std::vector<CalibrationStrike>& strikes, const SelectionParams& params) {
  std::set<int> series_ids;
  for (const auto& s : strikes) series_ids.insert(s.series);
  if (series_ids.size() < 2)
    throw std::runtime_error("impact calibration: the strikes form " + std::to_string(series_ids.size()) +
                             " series; cross-validation needs 2 or more");
  LocatorSelection sel;
  sel.series = static_cast<int>(series_ids.size());
  std::vector<std::vector<double>> held_out_costs(params.candidates.size());
  std::vector<ModeErrors> mode_errors(params.candidates.size());
  for (size_t ci = 0; ci < params.candidates.size(); ++ci) {
    const LocatorCandidate& c = params.candidates[ci];
    CandidateScore score;
    score.candidate = c;
    for (int left_out : series_ids) {
      std::vector<CalibrationStrike> train;
      std::vector<const CalibrationStrike*> test;
      for (const auto& s : strikes) {
        if (s.series == left_out)
          test.push_back(&s);
        else
          train.push_back(s);
      }
      try {
        const Fitted f = fit_candidate(c, train, params);
        score_fold(c, f, test, score, held_out_costs[ci], mode_errors[ci]);
      } catch (const std::runtime_error& e) {
        score.failed = true;
        score.failure = e.what();
        break;
      }
    }
    const int located = score.strikes - score.rejected;
    if (located > 0) score.mae_span /= located;
    sel.scores.push_back(score);
  }
  // Most right spans; then the smaller MAE; then the simpler (earlier) one.
  int best = -1;
  for (size_t ci = 0; ci < sel.scores.size(); ++ci) {
    const CandidateScore& s = sel.scores[ci];
    if (s.failed) continue;
    if (best < 0) {
      best = static_cast<int>(ci);
      continue;
    }
    const CandidateScore& b = sel.scores[static_cast<size_t>(best)];
    if (s.right_span > b.right_span || (s.right_span == b.right_span && s.mae_span < b.mae_span - 1e-12))
      best = static_cast<int>(ci);
  }
  if (best < 0)
    throw std::runtime_error("impact calibration: no locator could be fitted: " + sel.scores.front().failure);
  const CandidateScore& win = sel.scores[static_cast<size_t>(best)];
  sel.chosen = win.candidate;
  // Refit the winner (and the design document's, kept for comparison) on all strikes.
  Fitted all = fit_candidate(win.candidate, strikes, params);
  std::optional<DesignDocumentLocator> dd = all.dd;
  if (!dd) {
    try {
      dd = DesignDocumentLocator::fit(strikes);
    } catch (const std::runtime_error&) {}
  }
  if (all.wave) {
    std::vector<double> costs = held_out_costs[static_cast<size_t>(best)];
    std::sort(costs.begin(), costs.end());
    const double p95 =
        costs.empty()
            ? 0.0
            : costs[std::min(costs.size() - 1, static_cast<size_t>(0.95 * static_cast<double>(costs.size())))];
    sel.max_cost = std::max(params.max_cost_factor * p95, params.min_max_cost);
    all.wave->set_max_cost(sel.max_cost);
    // The position within each span: the mode with the least held-out error
    // (the model's unless another is clearly better, by 10 %).
    const ModeErrors& me = mode_errors[static_cast<size_t>(best)];
    for (int k = 1; k <= kSpanCount; ++k) {
      const auto i = static_cast<size_t>(k - 1);
      PositionMode mode = PositionMode::kModel;
      if (me.count[i] >= 3) {
        double best_err = me.sum[i][0];
        const PositionMode modes[3] = {PositionMode::kModel, PositionMode::kRegression, PositionMode::kMean};
        for (size_t m = 1; m < 3; ++m)
          if (me.sum[i][m] < 0.9 * best_err) {
            best_err = me.sum[i][m];
            mode = modes[m];
          }
        sel.position_error[i] = {me.sum[i][0] / me.count[i], me.sum[i][1] / me.count[i], me.sum[i][2] / me.count[i]};
      }
      sel.position_mode[i] = mode;
      all.wave->set_position_mode(k, mode);
    }
  }
  sel.locator = ImpactLocator(win.candidate.kind, dd, all.wave);
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s put %d of %d held-out strikes on the right span (MAE %.3f span) over %d series",
                win.candidate.name().c_str(), win.right_span, win.strikes, win.mae_span, sel.series);
  sel.reason = buf;
  return sel;
}

void to_json(nlohmann::json& out, const ImpactLocator& locator) {
  out = {{"kind", to_string(locator.kind())}};
  if (locator.design_document()) {
    nlohmann::json j;
    locator.design_document()->to_json(j);
    out["design_document"] = j;
  }
  if (locator.wave()) {
    nlohmann::json j;
    locator.wave()->to_json(j);
    out["wave"] = j;
  }
}

ImpactLocator impact_locator_from_json(const nlohmann::json& in) {
  const std::string kind = in.at("kind").get<std::string>();
  if (kind != "wave" && kind != "design-document")
    throw std::runtime_error("locator.kind must be \"wave\" or \"design-document\", not \"" + kind + "\"");
  std::optional<DesignDocumentLocator> dd;
  std::optional<WaveModel> wave;
  if (in.contains("design_document")) dd = DesignDocumentLocator::from_json(in.at("design_document"));
  if (in.contains("wave")) wave = WaveModel::from_json(in.at("wave"));
  const LocatorKind k = kind == "wave" ? LocatorKind::kWave : LocatorKind::kDesignDocument;
  if ((k == LocatorKind::kWave && !wave) || (k == LocatorKind::kDesignDocument && !dd))
    throw std::runtime_error("locator: kind \"" + kind + "\" has no fit in the file");
  return ImpactLocator(k, dd, wave);
}

}  // namespace boomsense::impacts
