#include "boomsense/report/document.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "boomsense/report/svg.hpp"

namespace boomsense::report {
namespace {

constexpr const char* kEstimateColour = "#d62728";   // red, as Figure 10
constexpr const char* kReferenceColour = "#1f77b4";  // blue

// printf into a std::string (checked by the compiler like printf).
__attribute__((format(printf, 1, 2))) std::string strf(const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return buf;
}

svg::Box to_box(const std::string& name, const ErrorStats& s) {
  return {name, s.min, s.p25, s.p50, s.p75, s.max, s.count};
}

std::vector<double> minus(const std::vector<double>& v, double t0) {
  std::vector<double> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = v[i] - t0;
  return out;
}

std::string stats_row(const char* name, const ErrorStats& s) {
  return strf("%-34s %7zu %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", name, s.count, s.mean, s.rmse, s.max_abs, s.p25,
              s.p50, s.p75);
}

}  // namespace

void ReportDocument::figure(const std::string& file, const std::string& svg_text, const std::string& caption) {
  figures_.emplace_back(file, svg_text);
  html_ += "<figure><img src=\"" + file + "\" alt=\"" + svg::escape(caption) + "\"><figcaption>" +
           svg::escape(caption) + "</figcaption></figure>\n";
}

void ReportDocument::heading(const std::string& h) { html_ += "<h2>" + svg::escape(h) + "</h2>\n"; }

void ReportDocument::raw_html(const std::string& h) { html_ += h; }

void ReportDocument::text(const std::string& t) {
  summary_ += t;
  html_ += "<pre>" + svg::escape(t) + "</pre>\n";
}

std::vector<std::pair<std::string, std::string>> ReportDocument::files() const {
  auto files = figures_;
  files.emplace_back("summary.txt", summary_);
  files.emplace_back("index.html",
                     "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>boomsense report</title>\n<style>"
                     "body{font-family:sans-serif;max-width:820px;margin:1em auto}table{border-collapse:collapse}"
                     "td,th{border:1px solid #aaa;padding:2px 8px;text-align:right}figure{margin:1em 0}"
                     "</style></head><body>\n<h1>boomsense report</h1>\n" +
                         html_ + "</body></html>\n");
  return files;
}

bool is_report_file_name(const std::string& name) {
  return name == "index.html" || name == "summary.txt" ||
         (name.size() > 4 && name.compare(name.size() - 4, 4, ".svg") == 0);
}

void add_angle_section(ReportDocument& rep, const std::vector<AngleSample>& est,
                       const crane::JointReferenceSeries& track, const std::vector<Label>& labels,
                       const std::string& estimates_name, const std::string& reference_name) {
  const auto eval = evaluate_angles(est, track);
  if (eval.t_s.empty())
    throw std::runtime_error(estimates_name + ": times " + strf("%.3f..%.3f", est.front().t_s, est.back().t_s) +
                             " do not overlap " + reference_name + " (" +
                             strf("%.3f..%.3f", track.first_s(), track.last_s()) + ")");
  const double t0 = eval.t_s.front();
  rep.heading("Joint angles");
  std::string t = strf("angles: %zu estimates with a reference, %zu without, %.1f s\n", eval.t_s.size(),
                       eval.without_reference, eval.t_s.back() - t0);
  t += strf("%-34s %7s %8s %8s %8s %8s %8s %8s\n", "error (deg), estimate - reference", "n", "mean", "rmse", "max|e|",
            "p25", "p50", "p75");
  t += stats_row("q2 lift", eval.q2) + stats_row("q3 transfer", eval.q3);
  std::vector<LabelGroup> groups;
  if (!labels.empty()) {
    groups = group_by_label(eval, labels);
    t += "per motion label (box number in the figures):\n";
    for (size_t g = 0; g < groups.size(); ++g)
      t += stats_row(strf("%2zu q2 %s", g + 1, groups[g].motion.c_str()).c_str(), groups[g].q2) +
           stats_row(strf("%2zu q3 %s", g + 1, groups[g].motion.c_str()).c_str(), groups[g].q3);
  }
  rep.text(t);

  const auto x = minus(eval.t_s, t0);
  for (int joint : {2, 3}) {
    svg::Axes ax;
    ax.title = joint == 2 ? "Lift angle q2: reference (blue) and estimate (red)"
                          : "Transfer angle q3: reference (blue) and estimate (red)";
    ax.x_label = strf("time since %.3f (s)", t0);
    ax.y_label = strf("q%d (deg)", joint);
    const auto& ref = joint == 2 ? eval.q2_ref_deg : eval.q3_ref_deg;
    const auto& est_deg = joint == 2 ? eval.q2_est_deg : eval.q3_est_deg;
    rep.figure(strf("q%d_trajectory.svg", joint),
               svg::line_plot(ax, {{"reference (CAN)", kReferenceColour, x, ref, false},
                                   {"estimate", kEstimateColour, x, est_deg, false}}),
               strf("q%d trajectory (as Figure 10)", joint));
  }
  svg::Axes ax;
  ax.title = "Angle error over time (estimate - reference)";
  ax.x_label = strf("time since %.3f (s)", t0);
  ax.y_label = "error (deg)";
  rep.figure("angle_error.svg",
             svg::line_plot(ax, {{"q2 lift", kReferenceColour, x, eval.q2_err_deg, false},
                                 {"q3 transfer", kEstimateColour, x, eval.q3_err_deg, false}}),
             "Angle error over time (as Figure 11)");
  ax = {};
  ax.title = "Angle error: median, 25-75 %, extremes";
  ax.y_label = "error (deg)";
  ax.width_px = 400;
  rep.figure("angle_error_box.svg", svg::box_plot(ax, {to_box("q2 lift", eval.q2), to_box("q3 transfer", eval.q3)}),
             "Angle error box plots (as Figure 12)");
  if (!groups.empty()) {
    for (int joint : {2, 3}) {
      std::vector<svg::Box> boxes;
      for (size_t g = 0; g < groups.size(); ++g)
        boxes.push_back(to_box(std::to_string(g + 1), joint == 2 ? groups[g].q2 : groups[g].q3));
      ax = {};
      ax.title = strf("q%d error per motion label (numbers as in the table)", joint);
      ax.y_label = "error (deg)";
      ax.width_px = std::max(760, 40 * static_cast<int>(groups.size()) + 80);
      rep.figure(strf("q%d_error_by_label.svg", joint), svg::box_plot(ax, boxes),
                 strf("q%d error per motion label", joint));
    }
  }
}

void add_impact_section(ReportDocument& rep, const std::vector<ImpactEvent>& events,
                        std::vector<ReferenceStrike> strikes, const std::vector<TrueImpact>& truth,
                        const crane::JointReferenceSeries* track, const crane::Kinematics& kin, double tol_s,
                        const std::string& events_name, const std::string& strikes_name) {
  std::stable_sort(strikes.begin(), strikes.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  if (!events.empty() && !strikes.empty() &&
      (events.back().t_s < strikes.front().t_s - tol_s || events.front().t_s > strikes.back().t_s + tol_s))
    throw std::runtime_error(events_name + ": times " + strf("%.3f..%.3f", events.front().t_s, events.back().t_s) +
                             " do not overlap " + strikes_name + " (" +
                             strf("%.3f..%.3f", strikes.front().t_s, strikes.back().t_s) + ")");
  // Observed time for the false-detection rate: the CAN log's span when
  // given (it covers the recording), else first to last of all the times.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& e : strikes) lo = std::min(lo, e.t_s), hi = std::max(hi, e.t_s);
  for (const auto& e : events) lo = std::min(lo, e.t_s), hi = std::max(hi, e.t_s);
  for (const auto& e : truth) lo = std::min(lo, e.t_s), hi = std::max(hi, e.t_s);
  if (track && !track->empty()) lo = track->first_s(), hi = track->last_s();
  if (!(lo < hi)) lo = hi = 0;
  size_t default_q = 0;
  auto joints_at = [&](double t_s) {
    if (track)
      if (const auto q = track->at(t_s)) return *q;
    ++default_q;
    return crane::JointState{};
  };
  const auto ev = evaluate_impacts(strikes, events, truth, kin, joints_at, hi - lo, tol_s);

  rep.heading("Impacts");
  std::string t =
      strf("impacts: %zu reference strikes, %zu events, pairing within %.0f ms\n", ev.strikes, ev.events, tol_s * 1e3);
  t += strf("right span: %zu of %zu paired (%.1f %%)\n", ev.right_span, ev.paired, ev.percent_right_span);
  t += strf("location error: MAE %.4f spans (mean %+.4f, variance %.4f, p50 |e| %.4f, max |e| %.4f); MAE %.3f m\n",
            ev.mae_units, ev.mean_err_units, ev.var_err_units, ev.abs_err_units.p50, ev.abs_err_units.max, ev.mae_m);
  t += strf("misses: %zu of %zu strikes (%.1f %%)\n", ev.misses, ev.strikes,
            ev.strikes ? 100.0 * static_cast<double>(ev.misses) / static_cast<double>(ev.strikes) : 0.0);
  t += strf("false detections: %zu (%.3f per minute over %.1f min)%s\n", ev.false_detections, ev.false_per_min,
            ev.duration_s / 60.0,
            truth.empty() ? "; no --impact-truth: every unpaired event counts"
                          : strf("; %zu more events match true non-reference impacts", ev.other_true).c_str());
  if (default_q > 0)
    t += strf("metres: %zu strikes without a CAN reference used the default q4 = %.2f m\n", default_q,
              crane::JointState{}.q4_m);
  t += "confusion matrix (rows: reference span, columns: estimated span)\n      S1   S2   S3   S4   S5\n";
  for (size_t r = 0; r < 5; ++r) {
    t += strf("S%zu ", r + 1);
    for (size_t c = 0; c < 5; ++c) t += strf("%5d", ev.confusion[r][c]);
    t += "\n";
  }
  rep.text(t);

  std::string table = "<table><tr><th>reference \\ estimate</th>";
  for (int c = 1; c <= 5; ++c) table += strf("<th>S%d</th>", c);
  table += "</tr>\n";
  for (size_t r = 0; r < 5; ++r) {
    table += strf("<tr><th>S%zu</th>", r + 1);
    for (size_t c = 0; c < 5; ++c) table += strf(r == c ? "<td><b>%d</b></td>" : "<td>%d</td>", ev.confusion[r][c]);
    table += "</tr>\n";
  }
  rep.raw_html(table + "</table>\n");

  const std::vector<std::string> names{"S1", "S2", "S3", "S4", "S5"};
  std::vector<std::vector<int>> counts(5);
  for (size_t r = 0; r < 5; ++r) counts[r].assign(ev.confusion[r].begin(), ev.confusion[r].end());
  svg::Axes ax;
  ax.title = "Confusion matrix by span";
  ax.x_label = "estimated span";
  ax.y_label = "reference span";
  ax.width_px = 420;
  ax.height_px = 340;
  rep.figure("impact_confusion.svg", svg::heat_map(ax, names, names, counts), "Confusion matrix (as Table 3)");
  ax = {};
  ax.title = "Impact location: estimate vs reference (0 = unit 1, k = unit k+1)";
  ax.x_label = "reference location (spans)";
  ax.y_label = "estimated location (spans)";
  ax.width_px = 460;
  ax.height_px = 420;
  ax.x_lo = ax.y_lo = 0;
  ax.x_hi = ax.y_hi = 5;
  ax.diagonal = true;
  rep.figure("impact_location.svg", svg::line_plot(ax, {{"", kEstimateColour, ev.ref_units, ev.est_units, true}}),
             "Impact location, estimate vs reference (as Figure 13)");
  std::vector<double> abs_err;
  for (double e : ev.err_units) abs_err.push_back(std::abs(e));
  const double top = abs_err.empty() ? 1.0 : std::max(0.5, *std::max_element(abs_err.begin(), abs_err.end()));
  const int bins = static_cast<int>(std::ceil(top / 0.05)) + 1;
  ax = {};
  ax.title = "Absolute location error distribution";
  ax.x_label = "|estimate - reference| (spans), bins of 0.05";
  ax.y_label = "strikes";
  rep.figure("impact_abs_error.svg", svg::histogram(ax, abs_err, 0.0, 0.05, bins),
             "Absolute location error (as Figure 14)");
}

}  // namespace boomsense::report
