#include "pose_flow.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "boomsense/pose/gyro_refinement.hpp"

namespace boomsense::offline::flow {
namespace {
constexpr double kBin_s = 0.01;
}  // namespace

void UnitLog::add(int unit, double t_s, const Eigen::Vector3d& accel, const Eigen::Vector3d& gyro, double temp_degC) {
  if (unit < 2 || unit > 5) return;
  auto& bins = bins_[static_cast<size_t>(unit)];
  const double key = std::floor(t_s / kBin_s);
  if (bins.empty() || std::floor(bins.back().t_s / kBin_s) != key) {
    Bin fresh;
    fresh.t_s = t_s;
    bins.push_back(fresh);
  }
  Bin& b = bins.back();
  b.accel_mps2 += accel;
  b.gyro_radps += gyro;
  b.temp_degC += temp_degC;
  ++b.n;
}

std::optional<std::pair<Eigen::Vector3d, double>> UnitLog::mean(int unit, double t0, double t1) const {
  const auto& bins = bins_[static_cast<size_t>(unit)];
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  double temp = 0;
  int n = 0;
  for (auto it = std::lower_bound(bins.begin(), bins.end(), t0, [](const Bin& b, double t) { return b.t_s < t; });
       it != bins.end() && it->t_s <= t1; ++it) {
    a += it->accel_mps2;
    temp += it->temp_degC;
    n += it->n;
  }
  if (n == 0) return std::nullopt;
  return std::pair{Eigen::Vector3d(a / n), temp / n};
}

std::optional<Eigen::Vector3d> UnitLog::mean_gyro(int unit, double t0, double t1) const {
  const auto& bins = bins_[static_cast<size_t>(unit)];
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  int n = 0;
  for (auto it = std::lower_bound(bins.begin(), bins.end(), t0, [](const Bin& b, double t) { return b.t_s < t; });
       it != bins.end() && it->t_s <= t1; ++it) {
    w += it->gyro_radps;
    n += it->n;
  }
  if (n == 0) return std::nullopt;
  return Eigen::Vector3d(w / n);
}

double UnitLog::first_s() const {
  double t = std::numeric_limits<double>::infinity();
  for (const auto& b : bins_)
    if (!b.empty()) t = std::min(t, b.front().t_s);
  return t;
}

double UnitLog::last_s() const {
  double t = -std::numeric_limits<double>::infinity();
  for (const auto& b : bins_)
    if (!b.empty()) t = std::max(t, b.back().t_s);
  return t;
}

void run_pass1(const calibration_files::PipelineInputs& in, const std::filesystem::path& recording,
               const crane::JointReferenceSeries* reference, const pipeline::PipelineParams& pp,
               const ReplayProgress& progress, UnitLog& log, const std::function<void(pipeline::Pipeline&)>& attach) {
  pipeline::Pipeline pass1(in.crane, in.imu, std::nullopt, std::nullopt, pp);
  if (attach) attach(pass1);
  auto other = pass1.on_unit_sample;
  pass1.on_unit_sample = [&](int unit, double t_s, const Eigen::Vector3d& a, const Eigen::Vector3d& w) {
    if (other) other(unit, t_s, a, w);
    log.add(unit, t_s, a, w, pass1.intake(unit).temp_degC);
  };
  replay_recording(pass1, recording, reference, progress);
  require_angle_units(pass1, in.crane, recording);
}

namespace {

std::vector<GridPoint> run_pass2(const calibration_files::PipelineInputs& in, const std::filesystem::path& recording,
                                 const crane::JointReferenceSeries* reference, const pose::PoseCalibration& cal,
                                 const pipeline::PipelineParams& pp, const ReplayProgress& progress,
                                 pipeline::PipelineStats* stats) {
  pipeline::Pipeline pipe(in.crane, in.imu, cal, std::nullopt, pp);
  std::vector<GridPoint> out;
  pipe.on_angles = [&](const pipeline::AngleOutput& o) {
    out.push_back({o.t_s, o.gamma_rad, o.gamma_valid, o.q1_rate_radps, o.q2_rate_radps, o.q3_rate_radps});
  };
  replay_recording(pipe, recording, reference, progress);
  if (stats) *stats = pipe.stats();
  return out;
}

}  // namespace

Runs run_passes(const calibration_files::PipelineInputs& in, const std::filesystem::path& recording,
                const crane::JointReferenceSeries* reference, const pose::PoseCalibration& base,
                const pipeline::PipelineParams& pp, const PoseDriveParams& params, const ReplayProgress& progress) {
  const auto with_offsets = [&](const Eigen::Vector3d& dir) {
    pose::PoseCalibration out = base;
    pose::PoseModel m;  // the offsets alone, where the angles drive the compensation (no ECU)
    m.beta2_rad = base.beta2_rad;
    m.beta3_rad = base.beta3_rad;
    for (int k = 2; k <= 5; ++k) m.offset_m[static_cast<size_t>(k)] = params.lever_probe_m * dir;
    out.model = m;
    return out;
  };
  Runs r;
  r.nominal = run_pass2(in, recording, reference, base, pp, progress, &r.stats);
  r.probe1 = run_pass2(in, recording, reference, with_offsets({1.0, 0.0, 0.0}), pp, progress, nullptr);
  r.probe2 = run_pass2(in, recording, reference, with_offsets({0.0, 1.0, 0.0}), pp, progress, nullptr);
  r.probe3 = run_pass2(in, recording, reference, with_offsets({0.0, 0.0, 1.0}), pp, progress, nullptr);
  pose::PoseCalibration plain = base;
  for (auto& g : plain.gyro) g.reset();
  r.plain = run_pass2(in, recording, reference, plain, pp, progress, nullptr);
  return r;
}

void set_levers(const Runs& runs, size_t i, double probe_m, pose::ModelSample& s) {
  const std::array<const std::vector<GridPoint>*, 3> probes{&runs.probe1, &runs.probe2, &runs.probe3};
  if (i >= runs.nominal.size()) return;
  const GridPoint& n = runs.nominal[i];
  for (const auto* p : probes)
    if (i >= p->size() || (*p)[i].t_s != n.t_s) return;
  for (int k = 2; k <= 5; ++k) {
    const auto ku = static_cast<size_t>(k);
    bool valid = n.valid[ku];
    for (const auto* p : probes) valid = valid && (*p)[i].valid[ku];
    if (!valid) continue;
    for (size_t c = 0; c < 3; ++c)
      s.lever_rad_per_m[ku][c] = pose::wrap_angle((*probes[c])[i].gamma_rad[ku] - n.gamma_rad[ku]) / probe_m;
  }
}

double joint_turn(int unit, const crane::JointState& q) {
  if (unit == 4) return q.q2_rad;
  if (unit == 2 || unit == 3) return q.q2_rad + q.q3_rad;
  return 0.0;
}

void refine_accelerometers(const calibration_files::PipelineInputs& in, const crane::Kinematics& kin,
                           const UnitLog& log, const std::vector<DriveRest>& rests,
                           const std::function<std::optional<double>(int, size_t)>& theta,
                           const std::function<std::array<double, 2>(size_t)>& bend, const PoseDriveParams& params,
                           pose::PoseCalibration& base, HeldOutReport& ho) {
  for (int k = 2; k <= 4; ++k) {
    const auto serial = in.crane.serial_by_unit.find(k);
    const calibration::ImuCalibration* imu =
        serial == in.crane.serial_by_unit.end() ? nullptr : in.imu.find(serial->second);
    if (!imu) continue;  // no temperature calibration: nothing to refine (SI scaling only)
    std::vector<Eigen::Vector3d> poses;
    for (const auto& pts : imu->pose_points) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (const auto& pt : pts) {
        const auto a = imu->accel_mps2(pt.accel_mps2, pt.temp_degC);
        sum += Eigen::Vector3d(a[0], a[1], a[2]);
      }
      if (!pts.empty()) poses.push_back(sum / static_cast<double>(pts.size()));
    }
    std::vector<pose::RestObservation> obs;
    for (size_t i = 0; i < rests.size(); ++i) {
      const DriveRest& r = rests[i];
      const auto m = log.mean(k, r.t0_s, r.t1_s);
      if (!m) continue;
      pose::RestObservation o;
      o.t_s = r.mid_s();
      o.duration_s = r.t1_s - r.t0_s;
      o.accel_mps2 = m->first;
      o.temp_degC = m->second;
      o.theta_rad = theta(k, i);
      o.bend_regressors = bend(i);
      obs.push_back(o);
    }
    pose::PlaneAxes axes = pose::plane_axes(kin, k);
    if (const auto& g = base.gyro[static_cast<size_t>(k)]; g && g->joint_axis)
      axes = pose::plane_axes_about(*g->joint_axis, axes);
    const Eigen::Vector3d cross(imu->accel_cross[0], imu->accel_cross[1], imu->accel_cross[2]);
    HeldOutReport::Unit u;
    u.unit = k;
    u.poses = poses.size();
    u.rests = obs.size();
    pose::AccelRefinementParams ap = params.accel;
    ap.gravity_mps2 = imu->gravity_mps2;
    // The poses may move as far as calib imu's own held-out residual says
    // its fit is loose (its file's score of the method it chose).
    for (const auto& sc : imu->scores)
      if (sc.method == imu->method && sc.folds > 0) ap.pose_tolerance_mps2 = sc.heldout_rms_mps2;
    u.accel = pose::refine_accelerometer(poses, obs, axes, cross, ap);
    if (u.accel.terms == pose::AccelTerms::kNone)  // calib imu's (negative: it did not fit them)
      u.accel.cross_sigma_rad =
          Eigen::Vector3d(imu->accel_cross_sigma[0], imu->accel_cross_sigma[1], imu->accel_cross_sigma[2]);
    else
      base.accel[static_cast<size_t>(k)] = u.accel.correction;
    ho.accel.push_back(u);
  }
}

void refine_gyros_by_gravity(const crane::Kinematics& kin, const UnitLog& log, const std::vector<DriveRest>& rests,
                             const PoseDriveParams& params, pose::PoseCalibration& base, HeldOutReport& ho,
                             const std::vector<int>& units, bool again) {
  for (int k : units) {
    if (!params.gyro_by_gravity || k < 2 || k > 5) continue;
    std::vector<pose::RestTurn> turns;
    const auto up_at = [&](const DriveRest& r) -> std::optional<Eigen::Vector3d> {
      const auto m = log.mean(k, r.t0_s, r.t1_s);
      if (!m) return std::nullopt;
      Eigen::Vector3d a = m->first;
      if (const auto& c = base.accel[static_cast<size_t>(k)]) a = c->apply(a);
      return a.normalized();
    };
    for (size_t i = 0; i + 1 < rests.size(); ++i) {
      const auto u0 = up_at(rests[i]), u1 = up_at(rests[i + 1]);
      const auto b0 = log.mean_gyro(k, rests[i].t0_s, rests[i].t1_s);
      const auto b1 = log.mean_gyro(k, rests[i + 1].t0_s, rests[i + 1].t1_s);
      if (!u0 || !u1 || !b0 || !b1) continue;
      pose::RestTurn t;
      t.up_start = *u0;
      t.up_end = *u1;
      // From the middle of one rest to the middle of the next; the bias the
      // rests show, linear in between.
      const double ta = rests[i].mid_s(), tb = rests[i + 1].mid_s();
      for (const auto& bin : log.bins(k)) {
        if (bin.t_s < ta || bin.t_s > tb || bin.n == 0) continue;
        const double x = (bin.t_s - ta) / (tb - ta);
        t.rate_radps.push_back(bin.gyro_radps / bin.n - ((1.0 - x) * *b0 + x * *b1));
        t.dt_s.push_back(kBin_s);
      }
      turns.push_back(std::move(t));
    }
    const std::optional<pose::UnitGyroCalibration> first = base.gyro[static_cast<size_t>(k)];
    const auto& g = again ? std::optional<pose::UnitGyroCalibration>{} : first;
    std::vector<Eigen::Vector3d> measured;
    if (g && g->joint_axis) measured.push_back(*g->joint_axis);
    if (g && g->slew_travel_rad > 0) measured.push_back(g->slew_axis);
    const Eigen::Matrix3d c0 = g ? g->correction : Eigen::Matrix3d::Identity();
    const pose::GyroRefinement r = pose::refine_gyro(turns, c0, measured, params.gyro_refinement);
    const std::string label = "unit " + std::to_string(k) + " gyro: ";
    const auto said = std::find_if(ho.gyro_refinement.begin(), ho.gyro_refinement.end(),
                                   [&](const std::string& line) { return line.starts_with(label); });
    const std::string line =
        label + r.why +
        (again && !r.kept && first ? " (against the refined accelerometer; the first refinement kept)" : "");
    if (said != ho.gyro_refinement.end())
      *said = line;  // refined again: in its place
    else
      ho.gyro_refinement.push_back(line);
    if (!r.kept) continue;
    const Eigen::Matrix3d d = r.correction * c0.inverse();
    pose::UnitGyroCalibration refined;
    if (g) {
      refined = *g;
    } else {
      // No ECU fit: the axes as the kinematics has them, now where gravity
      // says the corrected gyro turns (the slew axis is fixed in unit 5's
      // frame only).
      if (k != 5) refined.joint_axis = pose::plane_axes(kin, k).axis;
      if (k == 5) {
        refined.slew_axis = pose::slew_axis_in_unit5(kin);
        refined.slew_travel_rad = 1.0;  // the pipeline takes its slew axis
      }
    }
    refined.correction = r.correction;
    if (refined.joint_axis) refined.joint_axis = (d * *refined.joint_axis).normalized();
    refined.slew_axis = (d * refined.slew_axis).normalized();
    base.gyro[static_cast<size_t>(k)] = refined;
  }
}

pose::PoseCalibration choose_and_fit(const std::vector<pose::ModelSample>& with_gyros,
                                     const std::vector<pose::ModelSample>& without_gyros,
                                     const pose::PoseModelTerms& allowed, const PoseDriveParams& params,
                                     const pose::PoseCalibration& base, size_t rests, size_t slews,
                                     const std::string& what, HeldOutReport& ho, pose::GyroDecision gyros) {
  const auto select = [&](const std::vector<pose::ModelSample>& s) {
    if (!params.forced_terms) return pose::select_pose_model(s, allowed, params.model);
    pose::ModelSelection given;
    given.chosen = *params.forced_terms;
    given.tried.push_back(pose::heldout_score(s, given.chosen, params.model));
    given.steps.push_back("terms as given (--terms): " + given.chosen.describe());
    return given;
  };
  ho.with_gyros = select(with_gyros);
  ho.without_gyros = select(without_gyros);
  const auto best = [](const pose::ModelSelection& sel) -> const pose::HeldOutScore* {
    const pose::HeldOutScore* b = nullptr;
    for (const auto& t : sel.tried)
      if (!b || t.score() < b->score()) b = &t;
    return b;
  };
  const pose::HeldOutScore *on = best(ho.with_gyros), *off = best(ho.without_gyros);
  const double inf = std::numeric_limits<double>::infinity();
  const double best_on = on ? on->score() : inf, best_off = off ? off->score() : inf;
  bool any_gyro = false;
  for (const auto& g : base.gyro) any_gyro = any_gyro || g.has_value();
  // pose::GyroDecision (pose_model.hpp). Requiring the correction to help had,
  // without an ECU, dropped one the parts scored as a tie (fleet
  // development crane 310: 0.184 without, 0.187 with) and left the
  // uncorrected gyros' +-0.5 deg, one sign per slew direction. With the
  // ECU the same veto-only rule changed 3 of 12 development cranes, better
  // and worse (301 worse, 304 mixed, 311 better): that flow keeps its rule.
  ho.gyros_used = any_gyro && on && off && pose::keep_gyro_correction(*on, *off, gyros, params.gyro_min_gain);
  ho.gyro_decision = std::string("gyros' correction ") + (ho.gyros_used ? "kept" : "not kept") +
                     ": held-out lift + transfer " + fmt(3, best_off) + " deg without, " + fmt(3, best_on) + " with";
  const pose::ModelSelection& chosen = ho.gyros_used ? ho.with_gyros : ho.without_gyros;
  const std::vector<pose::ModelSample>& samples = ho.gyros_used ? with_gyros : without_gyros;
  pose::PoseModel model;
  try {
    model = pose::fit_pose_model(samples, chosen.chosen, params.model);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(what + ": " + e.what() + " (pause 3-5 s between motions)");
  }
  pose::PoseCalibration cal;
  cal.version = 3;
  cal.method = pose::PoseFitMethod::kRobust;
  cal.beta2_rad = model.beta2_rad;
  cal.beta3_rad = model.beta3_rad;
  if (model.terms.unit2) cal.beta3_unit2_rad = model.beta3_unit2_rad;
  cal.model = model;
  cal.accel = base.accel;
  if (ho.gyros_used) cal.gyro = base.gyro;
  cal.rests = rests;
  size_t used = 0;
  for (const auto& s : samples) used += s.kind == pose::ModelSample::Kind::kRest ? 1u : 0u;
  cal.samples_used = used;
  cal.envelope.known = true;
  cal.envelope.q2_min_rad = cal.envelope.q3_min_rad = 1e9;
  cal.envelope.q2_max_rad = cal.envelope.q3_max_rad = -1e9;
  for (const auto& s : samples) {
    cal.envelope.q2_min_rad = std::min(cal.envelope.q2_min_rad, s.q2_ref_rad);
    cal.envelope.q2_max_rad = std::max(cal.envelope.q2_max_rad, s.q2_ref_rad);
    cal.envelope.q3_min_rad = std::min(cal.envelope.q3_min_rad, s.q3_ref_rad);
    cal.envelope.q3_max_rad = std::max(cal.envelope.q3_max_rad, s.q3_ref_rad);
  }
  cal.notes.push_back(std::to_string(rests) + " rests, " + std::to_string(slews) + " steady slews, " +
                      std::to_string(chosen.tried.empty() ? 0 : chosen.tried.front().parts) + " held-out parts");
  for (const auto& u : ho.accel) cal.notes.push_back("unit " + std::to_string(u.unit) + " accelerometer: " + u.accel.why);
  for (const auto& n : ho.gyro_refinement) cal.notes.push_back(n);
  cal.notes.push_back(ho.gyro_decision);
  for (const auto& st : chosen.steps) cal.notes.push_back(st);
  return cal;
}

void note_lacks(double q2_lo, double q2_hi, double q3_lo, double q3_hi, size_t rests,
                const std::vector<SlewPhase>& slews, HeldOutReport& ho) {
  if (q2_hi - q2_lo < 30.0 * kDeg)
    ho.lacks.push_back("lift covered " + fmt(0, q2_lo / kDeg) + ".." + fmt(0, q2_hi / kDeg) +
                       " deg only: drive it over its working range (30 deg or more)");
  if (q3_hi - q3_lo < 60.0 * kDeg)
    ho.lacks.push_back("transfer covered " + fmt(0, q3_lo / kDeg) + ".." + fmt(0, q3_hi / kDeg) +
                       " deg only: drive it over its working range (60 deg or more)");
  if (rests < 6) ho.lacks.push_back(std::to_string(rests) + " rests: pause 3-5 s after each motion (6 or more rests)");
  bool pos = false, neg = false;
  double slow = 1e9, fast = 0;
  for (const auto& s : slews) {
    pos = pos || s.rate_radps > 0;
    neg = neg || s.rate_radps < 0;
    slow = std::min(slow, std::abs(s.rate_radps));
    fast = std::max(fast, std::abs(s.rate_radps));
  }
  if (!(pos && neg) || !(fast > 1.5 * slow))
    ho.lacks.push_back("steady slews both ways and at two rates (a slow and a fast one, 2 s or more each), for the "
                       "units' lever arms; the drive had " + std::to_string(slews.size()));
}

size_t report_in_sample(const pose::PoseCalibration& cal, const std::vector<pose::ModelSample>& samples,
                      const std::function<bool(const pose::ModelSample&)>& use, PoseFitReport& fit) {
  std::vector<double> e2, e3;
  for (const auto& s : samples) {
    if (!use(s)) continue;
    const auto q = pose::evaluate(*cal.model, s, s.bend);
    e2.push_back(pose::wrap_angle(q.q2_rad - s.q2_ref_rad) / kDeg);
    e3.push_back(pose::wrap_angle(q.q3_rad - s.q3_ref_rad) / kDeg);
  }
  fit.q2_error_deg = timing::compute_error_stats(e2);
  fit.q3_error_deg = timing::compute_error_stats(e3);
  fit.unit2_used = cal.model->terms.unit2;
  fit.calibration = cal;
  return e2.size();
}

std::string fmt(int decimals, double value) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, value);
  return b;
}

}  // namespace boomsense::offline::flow
