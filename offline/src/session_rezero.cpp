#include "boomsense/offline/session_rezero.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace boomsense::offline {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Of an even count the mean of the middle two: with two readings neither decides alone.
double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

std::string deg_text(double rad) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", rad / kDeg);
  return b;
}

}  // namespace

SessionRezero rezero_from_levels(const std::vector<RezeroSample>& run, const std::vector<LevelReading>& readings,
                                 const pose::PoseCalibration::LevelReference& reference, const std::string& levels_name,
                                 const RezeroParams& params) {
  SessionRezero out;
  // Per segment: (reading less the estimate, the reading) of the readings at a rest.
  std::vector<std::pair<double, const LevelReading*>> residuals[2];
  for (const auto& r : readings) {
    const std::string where = levels_name + ":" + std::to_string(r.line) + ": segment " + std::to_string(r.segment) +
                              " at " + std::to_string(r.t_s) + " s";
    const auto lo = std::lower_bound(run.begin(), run.end(), r.t_s - params.window_s,
                                     [](const RezeroSample& s, double t) { return s.t_s < t; });
    std::vector<double> est, gamma5, joint_rate, slew_rate;
    for (auto it = lo; it != run.end() && it->t_s <= r.t_s + params.window_s; ++it) {
      joint_rate.push_back(std::max(std::abs(it->q2_rate_radps), std::abs(it->q3_rate_radps)));
      slew_rate.push_back(std::abs(it->q1_rate_radps));
      est.push_back(r.segment == 2 ? it->q2_rad : it->q2_rad + it->q3_rad);
      if (it->gamma5_valid) gamma5.push_back(it->gamma5_rad);
    }
    if (est.size() < params.min_outputs) {
      out.dropped.push_back(where + ": no estimate there (outside the recording, or a gap): dropped");
      continue;
    }
    // The median rate over the window: a boom that moves does so at that
    // rate most of the time; the gyros' noise and a settling boom's ringing
    // peak for a moment.
    const double joint = median(joint_rate), slew = median(slew_rate);
    if (joint > params.still_joint_radps || slew > params.still_slew_radps) {
      out.dropped.push_back(where + ": the boom was moving (lift/transfer " + deg_text(joint) + " deg/s, slew " +
                            deg_text(slew) + " deg/s): dropped; read at a rest");
      continue;
    }
    if (reference.against_gravity && gamma5.empty()) {
      out.dropped.push_back(where + ": no column attitude there (unit 5) to take the tilt off: dropped");
      continue;
    }
    // As calib pose --levels: the angle is the reading (segment 3 less 90
    // deg) less the column's tilt when the level holds to gravity.
    const double tilt = reference.against_gravity ? reference.column_gamma_rad - median(gamma5) : 0.0;
    const double angle = r.inclination_deg * kDeg - (r.segment == 3 ? 0.5 * kPi : 0.0) - tilt;
    residuals[r.segment == 2 ? 0 : 1].push_back({std::remainder(angle - median(est), 2.0 * kPi), &r});
  }
  for (int k = 0; k < 2; ++k) {
    auto& res = residuals[k];
    if (res.empty())
      throw std::runtime_error(levels_name + ": no reading of segment " + std::to_string(k + 2) +
                               " at a rest of this recording: cannot re-zero (read segments 2 and 3 at a rest)");
    std::vector<double> v;
    for (const auto& x : res) v.push_back(x.first);
    const double med = median(v);
    std::vector<double> dev;
    for (double x : v) dev.push_back(std::abs(x - med));
    const double limit = std::max(params.outlier_rad, 4.0 * 1.4826 * median(dev));
    std::vector<double> good;
    for (const auto& [x, r] : res) {
      if (res.size() >= 3 && std::abs(x - med) > limit) {
        out.dropped.push_back(levels_name + ":" + std::to_string(r->line) + ": segment " + std::to_string(r->segment) +
                              " disagrees with the others by " + deg_text(x - med) + " deg: dropped");
        continue;
      }
      good.push_back(x);
    }
    out.used[k] = good.size();
    out.kept_rad[k] = good;
    (k == 0 ? out.beta2_change_rad : out.beta3_change_rad) =
        median(good) - reference.offset_rad[static_cast<size_t>(k)];
  }
  return out;
}

pose::PoseCalibration::LevelReference level_reference_from_drive(const std::vector<RezeroSample>& run,
                                                                 const std::vector<LevelReading>& readings,
                                                                 const std::string& levels_name, std::string& why,
                                                                 std::vector<std::string>& dropped,
                                                                 const RezeroParams& params) {
  using Reference = pose::PoseCalibration::LevelReference;
  // The spread of the readings about each segment's median, both segments together.
  const auto spread = [](const SessionRezero& r) {
    double ss = 0;
    size_t n = 0;
    for (const auto& kept : r.kept_rad) {
      const double med = median(kept);
      for (double x : kept) ss += (x - med) * (x - med), ++n;
    }
    return std::sqrt(ss / static_cast<double>(n));
  };
  // Against gravity the tilt is taken from unit 5's gravity angle about its
  // median over the drive (the constant goes into the offsets; about it the
  // differences stay small, far from the wrap at 180 deg).
  std::vector<double> gamma5;
  for (const auto& r : run)
    if (r.gamma5_valid) gamma5.push_back(r.gamma5_rad);
  const double c5 = gamma5.empty() ? 0.0 : median(gamma5);
  // Which horizontal: every reading counts (against the wrong one the
  // tilt's changes from rest to rest would look like outliers and be dropped).
  RezeroParams all = params;
  all.outlier_rad = 1e9;
  const Reference gravity_ref{true, c5, {0.0, 0.0}}, column_ref{false, 0.0, {0.0, 0.0}};
  const double sg = spread(rezero_from_levels(run, readings, gravity_ref, levels_name, all));
  const double sc = spread(rezero_from_levels(run, readings, column_ref, levels_name, all));
  // A tie (one rest, or no tilt) goes to gravity, as INTERFACES section 5 words a reading.
  const bool against_gravity = sg <= sc;
  const SessionRezero chosen =
      rezero_from_levels(run, readings, against_gravity ? gravity_ref : column_ref, levels_name, params);
  dropped = chosen.dropped;
  Reference ref{against_gravity, against_gravity ? c5 : 0.0, {chosen.beta2_change_rad, chosen.beta3_change_rad}};
  why = "the level's readings kept for later checks (replay --levels): against " +
        std::string(against_gravity ? "gravity" : "the column") + " (spread " + deg_text(sg) +
        " deg against gravity, " + deg_text(sc) + " against the column, " + std::to_string(chosen.used[0]) + " + " +
        std::to_string(chosen.used[1]) + " readings), reading - estimate " + deg_text(ref.offset_rad[0]) +
        " deg on segment 2, " + deg_text(ref.offset_rad[1]) + " on segment 3";
  return ref;
}

pose::PoseCalibration rezeroed(pose::PoseCalibration cal, const SessionRezero& change) {
  cal.beta2_rad += change.beta2_change_rad;
  cal.beta3_rad += change.beta3_change_rad;
  if (cal.beta3_unit2_rad) *cal.beta3_unit2_rad += change.beta3_change_rad;
  if (cal.model) {
    cal.model->beta2_rad += change.beta2_change_rad;
    cal.model->beta3_rad += change.beta3_change_rad;
    cal.model->beta3_unit2_rad += change.beta3_change_rad;
  }
  return cal;
}

}  // namespace boomsense::offline
