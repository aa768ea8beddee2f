// calib pose --levels: the joint-angle calibration of a crane without joint
// sensors, from a digital level's readings at a few rests of the drive
// (issue 23; docs/pose.md "Without an ECU").
//
//  1. Pass 1 (the IMU calibration alone): all units in 10 ms means.
//  2. Rests from the units themselves (every angle unit's gyro quiet),
//     steady slews from the slew unit's gyro; each level reading belongs to
//     the rest it was taken in (within 1 s), or it is named and dropped.
//  3. The gyros by gravity between the rests (their gains about the joints,
//     their axes; gyro_refinement.hpp).
//  4. The column's axis in unit 5's frame from the gravity cone of the rests
//     (column_axis.hpp): a level reads inclination against gravity, the
//     joint angle is against the column. Then the accelerometers from the
//     rests and the poses with the levels' angles (accel_refinement.hpp),
//     and the gyros of the units whose accelerometer was refined once more,
//     against it.
//  5. Provisional offsets from the readings (robust; a reading that
//     disagrees with the others is named and dropped), then pass 2 with
//     them, the estimate driving the motion compensation as at run time.
//  6. The samples: the level rests, and slews that did not move lift or
//     transfer, their reference the estimate of the two rests around them
//     or of the quiet just before a steady slew while the joints' gyros
//     stay still; the held-out choice and the final fit as with the ECU
//     (pose_flow.hpp).
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "boomsense/pose/column_axis.hpp"
#include "pose_drive_internal.hpp"
#include "pose_flow.hpp"

namespace boomsense::offline {
namespace {

using flow::kDeg;
using flow::kPi;

// A steady slew's pseudo reference (samples_of): the second before it with
// the slew unit below 1 deg/s and the estimate steady within 0.1 deg; lift
// and transfer below 0.3 deg/s on their units' gyros from then on (an
// operator's hydraulics move a joint by degrees a second or not at all;
// the slew leaks into a joint's axis by its few mrad of misalignment, 0.2
// deg/s at 40 deg/s).
constexpr double kQuietSlew_radps = 1.0 * kDeg;
constexpr double kSteadySpread_rad = 0.1 * kDeg;
constexpr double kStillJoint_radps = 0.3 * kDeg;

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

PoseDriveReport fit_pose_levels(const calibration_files::PipelineInputs& in, const std::filesystem::path& recording,
                                const std::vector<LevelReading>& readings, const std::string& levels_name,
                                const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                                const std::function<void(const std::string&)>& warn, const ReplayProgress& progress) {
  pipeline::PipelineParams pp = pipeline_params;
  pp.detect_impacts = false;
  PoseDriveReport rep;
  HeldOutReport& ho = rep.heldout;
  ho.ran = true;
  ho.levels = true;
  const crane::Kinematics kin(in.crane.geometry);
  const std::string what = recording.string() + " + " + levels_name;

  // 1. Pass 1.
  flow::UnitLog log;
  flow::run_pass1(in, recording, nullptr, pp, progress, log);
  const double t0 = log.first_s(), t1 = log.last_s();
  if (!(t1 > t0)) throw std::runtime_error(recording.string() + ": no frames of the angle units");

  // 2. Rests from the gyros of units 3, 4, 5 (0.1 s means), slews from unit 5's.
  const Eigen::Vector3d slew_axis5 = pose::slew_axis_in_unit5(kin);
  std::vector<double> grid_t, quiet, slew_t, slew_rate;
  {
    std::map<long, std::array<double, 3>> moving;  // 10 ms bin -> per unit |w|
    std::map<long, double> slewing;
    for (int k = 3; k <= 5; ++k) {
      const auto& bins = log.bins(k);
      for (size_t i = 0; i < bins.size(); ++i) {
        Eigen::Vector3d w = Eigen::Vector3d::Zero();
        int n = 0;
        for (size_t j = i >= 5 ? i - 5 : 0; j < std::min(bins.size(), i + 5); ++j) {
          w += bins[j].gyro_radps;
          n += bins[j].n;
        }
        if (n == 0) continue;
        const long key = std::lround(bins[i].t_s * 100.0);
        moving[key][static_cast<size_t>(k - 3)] = (w / n).norm();
        if (k == 5 && bins[i].n > 0) slewing[key] = (bins[i].gyro_radps / bins[i].n).dot(slew_axis5);
      }
    }
    for (const auto& [key, w] : moving) {
      grid_t.push_back(static_cast<double>(key) * 0.01);
      quiet.push_back(std::max({w[0], w[1], w[2]}));
    }
    for (const auto& [key, w] : slewing) {
      slew_t.push_back(static_cast<double>(key) * 0.01);
      slew_rate.push_back(w);
    }
  }
  RestParams rp;
  rp.settle_s = params.settle_s;
  rp.after_s = params.still_after_s;
  const std::vector<DriveRest> rests = motion_rests(grid_t, quiet, params.level_rest_rate_dps * kDeg, rp);
  const std::vector<SlewPhase> slews = steady_slews(slew_t, slew_rate);
  const DriveParts parts(rests, t0, t1);
  ho.rests = rests.size();
  ho.slew_phases = slews.size();
  ho.parts = parts.count();

  // Each reading to its rest (the contract: within about 1 s of it).
  struct Reading {
    LevelReading r;
    int rest = -1;
  };
  std::vector<Reading> matched;
  for (const auto& r : readings) {
    int which = -1;
    for (size_t i = 0; i < rests.size(); ++i)
      if (r.t_s >= rests[i].t0_s - 1.0 && r.t_s <= rests[i].t1_s + 1.0) which = static_cast<int>(i);
    if (which < 0) {
      const std::string why = levels_name + ":" + std::to_string(r.line) + ": reading at " + flow::fmt(3, r.t_s) +
                              " s is not at a rest of the drive (the boom moved within 1 s of it): dropped";
      ho.level_dropped.push_back(why);
      if (warn) warn(why);
      continue;
    }
    matched.push_back({r, which});
  }
  std::map<int, std::set<int>> rests_of;  // segment -> rests read
  for (const auto& m : matched) rests_of[m.r.segment].insert(m.rest);
  const auto thin = [&](const std::string& why) {
    throw std::runtime_error(what + ": the readings are too thin for a calibration: " + why +
                             " (read segments 2 and 3 at 3 or more rests, docs/pose.md)");
  };
  if (matched.empty()) thin("no reading is at a rest of the drive");
  if (rests_of[2].empty() || rests_of[3].empty())
    thin(std::string("no reading of segment ") + (rests_of[2].empty() ? "2" : "3") + " at a rest");
  if (rests_of[2].size() < 2 && rests_of[3].size() < 2) thin("one rest only");

  // 3. The gyros by gravity, the accelerometers with the levels' angles.
  pose::PoseCalibration base;
  base.angles_fitted = false;
  flow::refine_gyros_by_gravity(kin, log, rests, params, base, ho);
  const auto level_at = [&](int segment, size_t rest) -> std::optional<double> {
    std::vector<double> v;
    for (const auto& m : matched)
      if (m.rest == static_cast<int>(rest) && m.r.segment == segment) v.push_back(m.r.inclination_deg * kDeg);
    if (v.empty()) return std::nullopt;
    return median(v);
  };
  // 4. The column's axis in unit 5's frame. The slew angle at each rest from
  // unit 5's gyro about its slew axis, integrated.
  std::vector<Eigen::Vector3d> up5;
  std::vector<double> slew_at_rest;
  std::vector<size_t> up5_rest;
  {
    const auto& g5 = base.gyro[5];
    const Eigen::Matrix3d c5 = g5 ? g5->correction : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d axis = g5 ? g5->slew_axis : slew_axis5;
    double angle = 0;
    size_t next = 0;
    for (const auto& bin : log.bins(5)) {
      if (bin.n == 0) continue;
      angle += (c5 * (bin.gyro_radps / bin.n)).dot(axis) * 0.01;
      while (next < rests.size() && bin.t_s >= rests[next].mid_s()) {
        if (const auto m = log.mean(5, rests[next].t0_s, rests[next].t1_s)) {
          Eigen::Vector3d a = m->first;
          if (const auto& c = base.accel[5]) a = c->apply(a);
          up5.push_back(a.normalized());
          slew_at_rest.push_back(angle);
          up5_rest.push_back(next);
        }
        ++next;
      }
    }
  }
  pose::ColumnAxis column = pose::fit_column_axis(up5, slew_at_rest);
  if (!column.from_cone && base.gyro[5]) {
    // Too little slew between the rests for the cone: the column's axis as
    // unit 5's gyro turns about it, its axes refined by gravity (step 3).
    column.axis = base.gyro[5]->slew_axis;
    column.why += "; instead the axis unit 5's gyro (refined by gravity) turns about in the slews";
  }
  ho.column = column.why;
  const pose::PlaneAxes axes5 = pose::plane_axes(kin, 5);
  double c5 = pose::gravity_angle(axes5, column.axis);

  // Which horizontal the readings hold to. A level reads against gravity
  // (INTERFACES section 5): then the chassis' tilt in the boom's plane is in
  // them, and comes off as the column's tilt c5 - gamma5. A level zeroed on
  // the crane reads against its column: nothing comes off. The readings say
  // which: against the right one, lift + gamma4 - gamma5 stays put from rest
  // to rest (eq. 5); against the wrong one it moves with the tilt.
  const auto raw_gamma = [&](int unit, size_t rest) -> std::optional<double> {
    const auto m = log.mean(unit, rests[rest].t0_s, rests[rest].t1_s);
    if (!m) return std::nullopt;
    pose::PlaneAxes axes = pose::plane_axes(kin, unit);
    if (const auto& g = base.gyro[static_cast<size_t>(unit)]; g && g->joint_axis)
      axes = pose::plane_axes_about(*g->joint_axis, axes);
    return pose::gravity_angle(axes, m->first);
  };
  bool against_gravity = true;
  {
    std::vector<double> grav, column_rel;
    for (const auto& m : matched) {
      if (m.r.segment != 2) continue;
      const auto g4 = raw_gamma(4, static_cast<size_t>(m.rest)), g5 = raw_gamma(5, static_cast<size_t>(m.rest));
      if (!g4 || !g5) continue;
      grav.push_back(m.r.inclination_deg * kDeg + *g4 - c5);
      column_rel.push_back(m.r.inclination_deg * kDeg + *g4 - *g5);
    }
    const auto spread = [](std::vector<double> v) {
      const double med = median(v);
      double ss = 0;
      for (double x : v) ss += std::pow(pose::wrap_angle(x - med), 2);
      return std::sqrt(ss / static_cast<double>(v.size()));
    };
    if (grav.size() >= 3) {
      const double sg = spread(grav), sc = spread(column_rel);
      against_gravity = sg <= sc;
      ho.level_reference = std::string("the readings hold to ") +
                           (against_gravity ? "gravity (the chassis' tilt comes off them)"
                                            : "the crane's column (a level zeroed on the crane: no tilt comes off)") +
                           ": lift + gamma4 - column spreads " + flow::fmt(3, sg / kDeg) + " deg RMS against gravity, " +
                           flow::fmt(3, sc / kDeg) + " against the column";
    } else {
      ho.level_reference =
          "too few segment-2 readings to tell which horizontal they hold to: taken against gravity (INTERFACES 5)";
    }
  }
  // The column's tilt in the boom's plane to take off a reading (0 against the column).
  const auto tilt_at = [&](double gamma5) { return against_gravity ? c5 - gamma5 : 0.0; };

  flow::refine_accelerometers(
      in, kin, log, rests,
      [&](int unit, size_t i) -> std::optional<double> {
        // The unit's angle from the level on its segment: against gravity
        // as it reads, or taken against unit 5 (the chassis' tilt off).
        std::optional<double> incl = unit == 4 ? level_at(2, i) : level_at(3, i);
        if (!incl) return std::nullopt;
        if (unit != 4) *incl -= 0.5 * kPi;
        if (against_gravity) return incl;
        const auto g5 = raw_gamma(5, i);
        if (!g5) return std::nullopt;
        return *incl - *g5;
      },
      [&](size_t i) {
        const double q2 = level_at(2, i).value_or(0.0);
        const double q23 = level_at(3, i) ? *level_at(3, i) - 0.5 * kPi : q2;
        return pose::bend_regressors(q2, q23 - q2);
      },
      params, base, ho);
  // The gyros once more, against the refined accelerometers. E is upper
  // triangular (accel_refinement.hpp): with its cross-axis terms comes a
  // rotation of the accelerometer's frame of a few mrad, which a rest
  // cannot see (the offsets take it) but a slew does: the attitude filter
  // then holds the accelerometer's up against a gyro that turns about an
  // axis that far from it, and lags by the slew rate times its time
  // constant times the angle (0.2-0.6 deg at 20-30 deg/s, one sign per
  // direction, on the fleet's held-out crane 3000006). Refined against the
  // same ups, the gyro turns in the accelerometer's frame. The ECU's flow
  // refines the accelerometers first (pose_heldout.cpp); here their fit
  // needs the units' joint axes, which the first refinement gives. Units
  // 2..4 only (refine_accelerometers' units): unit 5's gyro, which the
  // column's cone used, stays. A refit that is not kept leaves the first.
  {
    std::vector<int> moved;
    for (int k = 2; k <= 4; ++k)
      if (base.accel[static_cast<size_t>(k)]) moved.push_back(k);
    flow::refine_gyros_by_gravity(kin, log, rests, params, base, ho, moved, /*again=*/true);
  }

  // 5. Provisional offsets from the readings and the rests' accelerometers,
  // robustly: beta2 = level2 - tilt + gamma4 - gamma5, beta3 = level3 - 90 deg - tilt + gamma3 - gamma5.
  const auto rest_gamma = [&](int unit, size_t rest) -> std::optional<double> {
    const auto m = log.mean(unit, rests[rest].t0_s, rests[rest].t1_s);
    if (!m) return std::nullopt;
    Eigen::Vector3d a = m->first;
    if (const auto& c = base.accel[static_cast<size_t>(unit)]) a = c->apply(a);
    pose::PlaneAxes axes = pose::plane_axes(kin, unit);
    if (const auto& g = base.gyro[static_cast<size_t>(unit)]; g && g->joint_axis)
      axes = pose::plane_axes_about(*g->joint_axis, axes);
    return pose::gravity_angle(axes, a);
  };
  std::vector<Reading> kept;
  double beta2 = 0, beta3 = 0;
  const auto offsets_from_readings = [&](bool report) {
  kept.clear();
  for (int segment : {2, 3}) {
    std::vector<std::pair<double, const Reading*>> votes;
    for (const auto& m : matched) {
      if (m.r.segment != segment) continue;
      const auto g = rest_gamma(segment == 2 ? 4 : 3, static_cast<size_t>(m.rest));
      const auto g5 = rest_gamma(5, static_cast<size_t>(m.rest));
      if (!g || !g5) continue;
      // beta = angle + gamma_k - gamma5, the angle the reading less the tilt.
      const double incl = m.r.inclination_deg * kDeg - (segment == 3 ? 0.5 * kPi : 0.0);
      votes.push_back({pose::wrap_angle(incl - tilt_at(*g5) + *g - *g5), &m});
    }
    if (votes.empty()) thin("no unit " + std::to_string(segment == 2 ? 4 : 3) + " data at the rests read");
    std::vector<double> v;
    for (const auto& x : votes) v.push_back(x.first);
    const double med = median(v);
    std::vector<double> dev;
    for (double x : v) dev.push_back(std::abs(pose::wrap_angle(x - med)));
    const double mad = 1.4826 * median(dev);
    // A reading off by more than 4 spreads (and 0.3 deg) from the others is
    // named and dropped: a level laid on a weld seam, a digit misread.
    const double limit = std::max(params.level_outlier_deg * kDeg, 4.0 * mad);
    std::vector<double> good;
    for (const auto& [x, m] : votes) {
      if (votes.size() >= 3 && std::abs(pose::wrap_angle(x - med)) > limit) {
        if (!report) continue;
        const std::string why = levels_name + ":" + std::to_string(m->r.line) + ": segment " +
                                std::to_string(segment) + " reading " + flow::fmt(3, m->r.inclination_deg) +
                                " deg disagrees with the others by " + flow::fmt(2, pose::wrap_angle(x - med) / kDeg) +
                                " deg: dropped";
        ho.level_dropped.push_back(why);
        if (warn) warn(why);
        continue;
      }
      good.push_back(x);
      kept.push_back(*m);
    }
    (segment == 2 ? beta2 : beta3) = median(good);
  }
  };
  offsets_from_readings(false);
  if (against_gravity && column.from_cone) {
    // Once more with the chassis' lean towards the load: each rest's reach
    // from these offsets (the tip's distance from the slew axis).
    std::vector<double> reach;
    for (size_t i : up5_rest) {
      const auto g3 = rest_gamma(3, i), g4 = rest_gamma(4, i), g5 = rest_gamma(5, i);
      crane::JointState q;
      q.q4_m = pp.default_extension_m;
      if (g3 && g4 && g5) {
        q.q2_rad = pose::wrap_angle(beta2 - *g4 + *g5);
        q.q3_rad = pose::wrap_angle(beta3 - *g3 + *g5 - q.q2_rad);
      }
      reach.push_back(kin.tip(q).translation().head<2>().norm());
    }
    const pose::ColumnAxis leaning = pose::fit_column_axis(up5, slew_at_rest, 60.0, axes5.axis, reach);
    if (leaning.from_cone && leaning.lean_deg_per_m != 0.0) {
      column = leaning;
      c5 = pose::gravity_angle(axes5, column.axis);
      ho.column = column.why;
    } else if (!reach.empty()) {
      // The lean's mean over the rests turns with the boom like unit 5's
      // clamp does: the cone takes it for the column's axis, and the lift
      // carries it (0.3-0.5 deg on the fleet's development cranes whose
      // drives rested at one reach). Said, since no fit can tell it.
      const auto [lo, hi] = std::minmax_element(reach.begin(), reach.end());
      ho.lacks.push_back("rests at one reach (" + flow::fmt(1, *lo) + ".." + flow::fmt(1, *hi) +
                         " m estimated,"
                         " 1 m of spread needed) with the readings against gravity: the chassis' lean towards the "
                         "load cannot be told from the column's axis and goes into the lift; rest at short and at long "
                         "reach, or read the level against the crane's column (zeroed on it)");
    }
  }
  offsets_from_readings(true);
  ho.level_readings = kept.size();
  pose::PoseCalibration provisional = base;
  provisional.angles_fitted = true;
  provisional.beta2_rad = beta2;
  provisional.beta3_rad = beta3;

  // Pass 2 with the provisional offsets: the estimate drives the
  // compensation, as in replay.
  const flow::Runs runs = flow::run_passes(in, recording, nullptr, provisional, pp, params, progress);
  rep.stats = runs.stats;
  if (const auto what_dropped = describe_dropped(rep.stats, recording); what_dropped && warn) warn(*what_dropped);

  // 6. The samples. The reference at a level rest: the readings less the
  // column's tilt (c5 - gamma5); during a slew between two rests whose
  // estimates agree (lift and transfer did not move): those rests' values.
  const auto estimate = [&](const flow::GridPoint& g) {
    const double q2 = pose::wrap_angle(beta2 - g.gamma_rad[4] + g.gamma_rad[5]);
    const double q23 = pose::wrap_angle(beta3 - g.gamma_rad[3] + g.gamma_rad[5]);
    return std::pair{q2, q23};
  };
  const auto samples_of = [&](const std::vector<flow::GridPoint>& run) {
    std::vector<pose::ModelSample> out;
    // The estimate at each rest (its grid points' median).
    std::vector<std::optional<std::pair<double, double>>> at_rest(rests.size());
    for (size_t r = 0; r < rests.size(); ++r) {
      std::vector<double> a, b;
      for (const auto& g : run)
        if (g.t_s >= rests[r].t0_s && g.t_s <= rests[r].t1_s && g.valid[3] && g.valid[4] && g.valid[5]) {
          const auto e = estimate(g);
          a.push_back(e.first);
          b.push_back(e.second);
        }
      if (!a.empty()) at_rest[r] = std::pair{median(a), median(b)};
    }
    // A steady slew's pseudo reference from the quiet just before it: lift
    // and transfer where they were then, as long as their gyros say they
    // have not moved since. The rests on either side may be farther off,
    // with other motion between them and the slew.
    const auto joints_still = [&](const flow::GridPoint& g) {
      return std::abs(g.lift_rate_radps) < kStillJoint_radps && std::abs(g.transfer_rate_radps) < kStillJoint_radps;
    };
    const auto window = [&](double from_s, double to_s) -> std::optional<std::pair<double, double>> {
      std::vector<double> a, b;
      for (const auto& g : run) {
        if (g.t_s < from_s || g.t_s > to_s) continue;
        if (!(g.valid[3] && g.valid[4] && g.valid[5]) || std::abs(g.slew_rate_radps) > kQuietSlew_radps ||
            !joints_still(g))
          return std::nullopt;
        const auto e = estimate(g);
        a.push_back(e.first);
        b.push_back(e.second);
      }
      if (a.size() < 50) return std::nullopt;
      const auto [a_lo, a_hi] = std::minmax_element(a.begin(), a.end());
      const auto [b_lo, b_hi] = std::minmax_element(b.begin(), b.end());
      if (*a_hi - *a_lo > kSteadySpread_rad || *b_hi - *b_lo > kSteadySpread_rad) return std::nullopt;
      return std::pair{median(a), median(b)};
    };
    // Per phase: the quiet's estimate, and until when the joints stayed still.
    std::vector<std::optional<std::pair<double, double>>> at_phase(slews.size());
    std::vector<double> still_until(slews.size(), -1e300);
    for (size_t p = 0; p < slews.size(); ++p) {
      double quiet_before = -1e300;
      for (const auto& g : run) {
        if (g.t_s >= slews[p].t0_s) break;
        if (std::abs(g.slew_rate_radps) <= kQuietSlew_radps) quiet_before = g.t_s;
      }
      at_phase[p] = window(quiet_before - 1.0, quiet_before);
      if (!at_phase[p]) continue;
      for (const auto& g : run) {
        if (g.t_s < quiet_before) continue;
        if (g.t_s > slews[p].t1_s || !joints_still(g)) break;
        still_until[p] = g.t_s;
      }
    }
    struct SlewReference {
      std::pair<double, double> q;  // q2, q2 + q3
      int group = 0;
    };
    const auto slew_reference = [&](const flow::GridPoint& g) -> std::optional<SlewReference> {
      if (!(std::abs(g.slew_rate_radps) > 0.1)) return std::nullopt;
      const auto e = estimate(g);
      const auto near = [&](const std::pair<double, double>& q) {  // lift or transfer did not move (and come back)
        return std::abs(pose::wrap_angle(e.first - q.first)) <= 2.0 * kDeg &&
               std::abs(pose::wrap_angle(e.second - q.second)) <= 2.0 * kDeg;
      };
      // Between rests r and r + 1: a slew that left lift and transfer where they were.
      size_t r = 0;
      while (r + 1 < rests.size() && rests[r + 1].t0_s < g.t_s) ++r;
      if (r + 1 < rests.size() && g.t_s >= rests[r].t1_s && at_rest[r] && at_rest[r + 1]) {
        const auto& a = *at_rest[r];
        const auto& b = *at_rest[r + 1];
        // The pseudo reference: the rests' values with the offsets the level
        // rests give (the betas cancel in what the lever arms see).
        if (std::abs(pose::wrap_angle(a.first - b.first)) <= 0.15 * kDeg &&
            std::abs(pose::wrap_angle(a.second - b.second)) <= 0.15 * kDeg && near(a))
          return SlewReference{{0.5 * (a.first + b.first), 0.5 * (a.second + b.second)}, 100000 + static_cast<int>(r)};
      }
      for (size_t p = 0; p < slews.size(); ++p)
        if (at_phase[p] && g.t_s >= slews[p].t0_s && g.t_s <= still_until[p] && near(*at_phase[p]))
          return SlewReference{*at_phase[p], 200000 + static_cast<int>(p)};
      return std::nullopt;
    };
    for (size_t i = 0; i < run.size(); ++i) {
      const flow::GridPoint& g = run[i];
      if (!(g.valid[3] && g.valid[4] && g.valid[5])) continue;
      pose::ModelSample s;
      s.t_s = g.t_s;
      s.gamma_rad = g.gamma_rad;
      s.valid = g.valid;
      flow::set_levers(runs, i, params.lever_probe_m, s);
      s.part = parts.part_of(g.t_s);
      int rest = -1;
      for (size_t r = 0; r < rests.size(); ++r)
        if (g.t_s >= rests[r].t0_s && g.t_s <= rests[r].t1_s) rest = static_cast<int>(r);
      if (rest >= 0) {
        const auto l2 = level_at(2, static_cast<size_t>(rest)), l3 = level_at(3, static_cast<size_t>(rest));
        bool ok2 = false, ok3 = false;
        for (const auto& k : kept) {
          ok2 = ok2 || (k.rest == rest && k.r.segment == 2);
          ok3 = ok3 || (k.rest == rest && k.r.segment == 3);
        }
        if (!(l2 && l3 && ok2 && ok3)) continue;  // no (trusted) reference at this rest
        const double tilt = tilt_at(g.gamma_rad[5]);
        s.q2_ref_rad = pose::wrap_angle(*l2 - tilt);
        s.q3_ref_rad = pose::wrap_angle(*l3 - 0.5 * kPi - tilt - s.q2_ref_rad);
        s.kind = pose::ModelSample::Kind::kRest;
        s.group = rest;
      } else {
        const auto ref = slew_reference(g);
        if (!ref) continue;
        s.q2_ref_rad = ref->q.first;
        s.q3_ref_rad = pose::wrap_angle(ref->q.second - s.q2_ref_rad);
        s.kind = pose::ModelSample::Kind::kSlew;
        s.group = ref->group;
      }
      s.bend = pose::bend_regressors(s.q2_ref_rad, s.q3_ref_rad);
      for (const auto& ph : slews) s.in_slew = s.in_slew || (g.t_s >= ph.t0_s && g.t_s <= ph.t1_s);
      out.push_back(s);
    }
    return out;
  };
  const std::vector<pose::ModelSample> samples = samples_of(runs.nominal);
  const std::vector<pose::ModelSample> samples_plain = samples_of(runs.plain);
  pose::PoseModelTerms allowed;
  size_t slew_samples = 0, with_u2 = 0, level_rests = 0;
  std::set<int> rest_groups;
  for (const auto& s : samples) {
    slew_samples += s.kind == pose::ModelSample::Kind::kSlew ? 1u : 0u;
    with_u2 += s.valid[2] ? 1u : 0u;
    if (s.kind == pose::ModelSample::Kind::kRest) rest_groups.insert(s.group);
  }
  level_rests = rest_groups.size();
  allowed.lever_arms = slew_samples >= 300;
  allowed.bend_inner = allowed.bend_outer = level_rests >= 4;
  allowed.unit2 = with_u2 * 2 >= samples.size();
  pose::PoseCalibration cal = flow::choose_and_fit(samples, samples_plain, allowed, params, base, rests.size(),
                                                   slews.size(), what, ho, pose::GyroDecision::kVetoOnly);
  // How a later session's readings compare with the estimate (replay --levels).
  cal.level = pose::PoseCalibration::LevelReference{against_gravity, c5};
  // The envelope: the whole drive, as the estimate saw it.
  cal.envelope.q2_min_rad = cal.envelope.q3_min_rad = 1e9;
  cal.envelope.q2_max_rad = cal.envelope.q3_max_rad = -1e9;
  for (const auto& g : runs.nominal) {
    if (!(g.valid[3] && g.valid[4] && g.valid[5])) continue;
    const auto e = estimate(g);
    cal.envelope.q2_min_rad = std::min(cal.envelope.q2_min_rad, e.first);
    cal.envelope.q2_max_rad = std::max(cal.envelope.q2_max_rad, e.first);
    const double q3 = pose::wrap_angle(e.second - e.first);
    cal.envelope.q3_min_rad = std::min(cal.envelope.q3_min_rad, q3);
    cal.envelope.q3_max_rad = std::max(cal.envelope.q3_max_rad, q3);
  }
  for (const auto& s : slews)
    cal.envelope.slew_rate_max_radps = std::max(cal.envelope.slew_rate_max_radps, std::abs(s.rate_radps));
  flow::note_lacks(cal.envelope.q2_min_rad, cal.envelope.q2_max_rad, cal.envelope.q3_min_rad, cal.envelope.q3_max_rad,
                   rests.size(), slews, ho);
  if (level_rests < 3)
    ho.lacks.push_back(std::to_string(level_rests) +
                       " rests with both segments read: read the level at 3 or more rests at different poses, so a "
                       "bad reading shows");
  cal.notes.insert(cal.notes.begin(), ho.level_reference);
  cal.notes.insert(cal.notes.begin(), column.why);
  cal.notes.insert(cal.notes.begin(), std::to_string(kept.size()) + " level readings of " +
                                          std::to_string(readings.size()) + " used, at " +
                                          std::to_string(level_rests) + " rests (no ECU)");

  rep.fit.samples = samples.size();
  // In sample: the rests (the levels' reference holds there only).
  rep.fit.still_samples = flow::report_in_sample(cal, ho.gyros_used ? samples : samples_plain,
                                                 [](const pose::ModelSample& s) {
                                                   return s.kind == pose::ModelSample::Kind::kRest;
                                                 },
                                                 rep.fit);
  return rep;
}

}  // namespace boomsense::offline
