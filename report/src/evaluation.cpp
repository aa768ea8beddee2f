#include "boomsense/report/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace boomsense::report {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

}  // namespace

AngleEvaluation evaluate_angles(const std::vector<AngleSample>& estimates,
                                const crane::JointReferenceSeries& reference) {
  AngleEvaluation e;
  for (const AngleSample& s : estimates) {
    const std::optional<crane::JointState> q = reference.at(s.t_s);
    if (!q) {
      ++e.without_reference;
      continue;
    }
    const double r2 = q->q2_rad * kDegPerRad, r3 = q->q3_rad * kDegPerRad;
    e.t_s.push_back(s.t_s);
    e.q2_est_deg.push_back(s.q2_deg);
    e.q3_est_deg.push_back(s.q3_deg);
    e.q2_ref_deg.push_back(r2);
    e.q3_ref_deg.push_back(r3);
    // Eq. 7 of the design document: error = estimate - reference.
    e.q2_err_deg.push_back(s.q2_deg - r2);
    e.q3_err_deg.push_back(s.q3_deg - r3);
  }
  e.q2 = timing::compute_error_stats(e.q2_err_deg);
  e.q3 = timing::compute_error_stats(e.q3_err_deg);
  return e;
}

std::vector<LabelGroup> group_by_label(const AngleEvaluation& eval, std::vector<Label> labels) {
  std::stable_sort(labels.begin(), labels.end(), [](const Label& a, const Label& b) { return a.t_s < b.t_s; });
  std::vector<LabelGroup> groups;
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < eval.t_s.size(); ++i) {
    auto it =
        std::upper_bound(labels.begin(), labels.end(), eval.t_s[i], [](double t, const Label& l) { return t < l.t_s; });
    const std::string name = it == labels.begin() ? std::string("(unlabelled)") : (it - 1)->motion;
    auto [pos, inserted] = index.try_emplace(name, groups.size());
    if (inserted) groups.push_back(LabelGroup{name, {}, {}, {}, {}});
    LabelGroup& g = groups[pos->second];
    g.q2_err_deg.push_back(eval.q2_err_deg[i]);
    g.q3_err_deg.push_back(eval.q3_err_deg[i]);
  }
  for (auto& g : groups) {
    g.q2 = timing::compute_error_stats(g.q2_err_deg);
    g.q3 = timing::compute_error_stats(g.q3_err_deg);
  }
  return groups;
}

std::vector<int> pair_by_time(const std::vector<double>& reference_s, const std::vector<double>& event_s,
                              double tolerance_s) {
  if (!std::is_sorted(reference_s.begin(), reference_s.end()) || !std::is_sorted(event_s.begin(), event_s.end()))
    throw std::invalid_argument("pair_by_time: times must be sorted ascending");
  std::vector<int> result(reference_s.size(), -1);
  size_t i = 0, j = 0;
  while (i < reference_s.size() || j < event_s.size()) {
    // One cluster: a run of merged times with no gap above the tolerance.
    const size_t i0 = i, j0 = j;
    double last = -std::numeric_limits<double>::infinity();
    while (i < reference_s.size() || j < event_s.size()) {
      const bool take_ref = j >= event_s.size() || (i < reference_s.size() && reference_s[i] <= event_s[j]);
      const double t = take_ref ? reference_s[i] : event_s[j];
      if (t - last > tolerance_s && (i > i0 || j > j0)) break;
      last = t;
      if (take_ref)
        ++i;
      else
        ++j;
    }
    const size_t n = i - i0, m = j - j0;
    if (n == 0 || m == 0) continue;
    // best[a][b]: (pairs, sum |dt|) using the first a references and b events.
    struct Cell {
      int pairs = 0;
      double sum = 0;
    };
    auto better = [](const Cell& x, const Cell& y) {
      return x.pairs > y.pairs || (x.pairs == y.pairs && x.sum < y.sum - 1e-12);
    };
    std::vector<Cell> best((n + 1) * (m + 1));
    auto cell = [&](size_t a, size_t b) -> Cell& { return best[a * (m + 1) + b]; };
    for (size_t a = 1; a <= n; ++a) {
      for (size_t b = 1; b <= m; ++b) {
        Cell c = cell(a - 1, b);
        if (better(cell(a, b - 1), c)) c = cell(a, b - 1);
        const double d = std::abs(reference_s[i0 + a - 1] - event_s[j0 + b - 1]);
        if (d <= tolerance_s) {
          Cell with{cell(a - 1, b - 1).pairs + 1, cell(a - 1, b - 1).sum + d};
          if (better(with, c)) c = with;
        }
        cell(a, b) = c;
      }
    }
    // Walk back from (n, m), taking a match wherever it produced the optimum.
    size_t a = n, b = m;
    while (a > 0 && b > 0) {
      const Cell& c = cell(a, b);
      const double d = std::abs(reference_s[i0 + a - 1] - event_s[j0 + b - 1]);
      const Cell& diag = cell(a - 1, b - 1);
      if (d <= tolerance_s && diag.pairs + 1 == c.pairs && std::abs(diag.sum + d - c.sum) < 1e-9) {
        result[i0 + a - 1] = static_cast<int>(j0 + b - 1);
        --a;
        --b;
      } else if (cell(a - 1, b).pairs == c.pairs && std::abs(cell(a - 1, b).sum - c.sum) < 1e-9) {
        --a;
      } else {
        --b;
      }
    }
  }
  return result;
}

ImpactEvaluation evaluate_impacts(const std::vector<ReferenceStrike>& strikes, const std::vector<ImpactEvent>& events,
                                  const std::vector<TrueImpact>& truth, const crane::Kinematics& kinematics,
                                  const std::function<crane::JointState(double t_s)>& joints_at, double duration_s,
                                  double tolerance_s) {
  ImpactEvaluation r;
  r.strikes = strikes.size();
  r.events = events.size();
  r.duration_s = duration_s;
  std::vector<double> ref_t, ev_t, true_t;
  for (const auto& s : strikes) ref_t.push_back(s.t_s);
  for (const auto& e : events) ev_t.push_back(e.t_s);
  for (const auto& t : truth) true_t.push_back(t.t_s);
  std::sort(true_t.begin(), true_t.end());
  r.event_of_strike = pair_by_time(ref_t, ev_t, tolerance_s);

  std::vector<bool> event_paired(events.size(), false);
  double sum_abs = 0, sum = 0, sum_sq = 0, sum_abs_m = 0;
  std::vector<double> abs_units;
  for (size_t i = 0; i < strikes.size(); ++i) {
    const int k = r.event_of_strike[i];
    if (k < 0) {
      ++r.misses;
      continue;
    }
    const ReferenceStrike& s = strikes[i];
    const ImpactEvent& e = events[static_cast<size_t>(k)];
    event_paired[static_cast<size_t>(k)] = true;
    ++r.paired;
    if (s.span >= 1 && s.span <= 5 && e.span >= 1 && e.span <= 5)
      ++r.confusion[static_cast<size_t>(s.span - 1)][static_cast<size_t>(e.span - 1)];
    if (s.span == e.span) ++r.right_span;
    const double ru = span_units(s.span, s.position), eu = span_units(e.span, e.position);
    const crane::JointState q = joints_at(s.t_s);
    const double em = kinematics.span_arc_m(e.span, e.position, q) - kinematics.span_arc_m(s.span, s.position, q);
    r.t_s.push_back(s.t_s);
    r.ref_units.push_back(ru);
    r.est_units.push_back(eu);
    r.err_units.push_back(eu - ru);
    r.err_m.push_back(em);
    abs_units.push_back(std::abs(eu - ru));
    sum_abs += std::abs(eu - ru);
    sum += eu - ru;
    sum_sq += (eu - ru) * (eu - ru);
    sum_abs_m += std::abs(em);
  }
  r.event_false.assign(events.size(), false);
  for (size_t k = 0; k < events.size(); ++k) {
    if (event_paired[k]) continue;
    // A true impact that is not a reference strike (e.g. the tool's 'marker'
    // ground contact) explains the event: it is not a false detection.
    auto it = std::lower_bound(true_t.begin(), true_t.end(), events[k].t_s - tolerance_s);
    if (it != true_t.end() && *it <= events[k].t_s + tolerance_s) {
      ++r.other_true;
    } else {
      ++r.false_detections;
      r.event_false[k] = true;
    }
  }
  if (r.paired > 0) {
    const double n = static_cast<double>(r.paired);
    r.percent_right_span = 100.0 * static_cast<double>(r.right_span) / n;
    r.mae_units = sum_abs / n;
    r.mean_err_units = sum / n;
    r.var_err_units = std::max(0.0, sum_sq / n - r.mean_err_units * r.mean_err_units);
    r.mae_m = sum_abs_m / n;
  }
  r.abs_err_units = timing::compute_error_stats(abs_units);
  r.false_per_min = duration_s > 0 ? static_cast<double>(r.false_detections) / (duration_s / 60.0) : 0.0;
  return r;
}

}  // namespace boomsense::report
