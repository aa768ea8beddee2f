// calib pose with the ECU's reference, its terms chosen held out (issue 22;
// docs/pose.md "calib pose").
//
//  1. Pass 1 (the IMU calibration alone, the reference pose driving the
//     motion compensation): each unit's gyro over 0.25 s windows against
//     the reference (GyroAxisCollector), and all units in 10 ms means.
//  2. The drive cut into rests, steady slews and parts (drive_parts.hpp).
//  3. Each unit's accelerometer refined from the rests and calib imu's
//     still poses together, kept where held out (accel_refinement.hpp); the
//     gyros' axes refined by gravity between the rests (gyro_refinement.hpp).
//  4. Pass 2 with the gyros corrected and the accelerometers refined, twice
//     more with every unit's clamp shifted along its joint plane's axes
//     (lever_probe_m), once more with the gyros as calibrated (pose_flow.hpp).
//  5. The model's terms chosen leave-one-part-out with the gyros corrected
//     and without; the final fit on all parts, the envelope, and the sanity
//     checks of issue 12 (the reference and the recording agree).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pose_drive_internal.hpp"
#include "pose_flow.hpp"

namespace boomsense::offline {
namespace {

using flow::kDeg;

bool inside(const std::vector<DriveRest>& rests, double t, int& which) {
  for (size_t i = 0; i < rests.size(); ++i)
    if (t >= rests[i].t0_s && t <= rests[i].t1_s) {
      which = static_cast<int>(i);
      return true;
    }
  return false;
}

bool inside(const std::vector<SlewPhase>& slews, double t) {
  return std::any_of(slews.begin(), slews.end(), [t](const SlewPhase& s) { return t >= s.t0_s && t <= s.t1_s; });
}

}  // namespace

PoseDriveReport fit_pose_drive_heldout(const calibration_files::PipelineInputs& in,
                                       const std::filesystem::path& recording,
                                       const crane::JointReferenceSeries& reference, const std::string& reference_name,
                                       const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                                       const std::function<void(const std::string&)>& warn,
                                       const ReplayProgress& progress) {
  pipeline::PipelineParams pp = pipeline_params;
  pp.detect_impacts = false;
  PoseDriveReport rep;
  HeldOutReport& ho = rep.heldout;
  ho.ran = true;
  const crane::Kinematics kin(in.crane.geometry);

  // 1. Pass 1.
  flow::UnitLog log;
  std::optional<GyroAxisCollector> gyros;
  flow::run_pass1(in, recording, &reference, pp, progress, log,
                  [&](pipeline::Pipeline& p) { gyros.emplace(p, reference, params); });
  rep.gyros = gyros->result();
  rep.gyros_fitted = true;
  pose::PoseCalibration base;
  base.angles_fitted = false;
  take_fitted_gyros(rep.gyros, base, warn, " against the ECU", "");
  // From here on the ECU's readings at the times they describe: the rests,
  // the slews, the compensation and the samples.
  const double latency = rep.gyros.latency_s;
  std::vector<crane::JointReference> retimed = reference.samples();
  for (auto& r : retimed) r.t_s -= latency;
  const crane::JointReferenceSeries timed(std::move(retimed), reference.max_gap_s());

  // 2. Rests, steady slews, parts.
  const double t0 = log.first_s(), t1 = log.last_s();
  if (!(t1 > t0)) throw std::runtime_error(recording.string() + ": no frames of the angle units");
  RestParams rp;
  rp.still_travel_rad = params.still_travel_deg * kDeg;
  rp.settle_s = params.settle_s;
  rp.after_s = params.still_after_s;
  const std::vector<DriveRest> rests = reference_rests(timed, t0, t1, rp);
  std::vector<double> rate_t, rate;
  reference_slew_rate(timed, t0, t1, rate_t, rate);
  const std::vector<SlewPhase> slews = steady_slews(rate_t, rate);
  const DriveParts parts(rests, t0, t1);
  ho.rests = rests.size();
  ho.slew_phases = slews.size();
  ho.parts = parts.count();

  // 3. The accelerometers. The units' angles at the rests are taken against
  // unit 5's (on the slew column): the chassis leans differently at every
  // slew angle, and all units lean with it.
  std::vector<std::optional<double>> column_angle(rests.size());
  const pose::PlaneAxes axes5 = pose::plane_axes(kin, 5);
  for (size_t i = 0; i < rests.size(); ++i)
    if (const auto m = log.mean(5, rests[i].t0_s, rests[i].t1_s)) column_angle[i] = pose::gravity_angle(axes5, m->first);
  flow::refine_accelerometers(
      in, kin, log, rests,
      [&](int unit, size_t i) -> std::optional<double> {
        if (!column_angle[i]) return std::nullopt;
        return flow::joint_turn(unit, rests[i].q) - *column_angle[i];
      },
      [&](size_t i) { return pose::bend_regressors(rests[i].q.q2_rad, rests[i].q.q3_rad); }, params, base, ho);
  flow::refine_gyros_by_gravity(kin, log, rests, params, base, ho);

  // 4. Pass 2. The reference's pose drives the compensation, but not its
  // extension: replay and the live client run without the ECU, where the
  // extension is the assumed one, and unit 2 on the telescope must be judged
  // as it will be used.
  std::vector<crane::JointReference> assumed = timed.samples();
  for (auto& r : assumed) r.q.q4_m = pp.default_extension_m;
  const crane::JointReferenceSeries compensation(std::move(assumed), timed.max_gap_s());
  const flow::Runs runs = flow::run_passes(in, recording, &compensation, base, pp, params, progress);
  rep.stats = runs.stats;
  if (const auto what = describe_dropped(rep.stats, recording); what && warn) warn(*what);

  // The samples of one run, against the reference at their times.
  const auto samples_of = [&](const std::vector<flow::GridPoint>& run) {
    std::vector<pose::ModelSample> out;
    int slew_group = 0;
    bool slewing = false;
    for (size_t i = 0; i < run.size(); ++i) {
      const flow::GridPoint& g = run[i];
      const auto q = timed.at(g.t_s);
      if (!q) continue;
      pose::ModelSample s;
      s.t_s = g.t_s;
      s.gamma_rad = g.gamma_rad;
      s.valid = g.valid;
      flow::set_levers(runs, i, params.lever_probe_m, s);
      s.q2_ref_rad = q->q2_rad;
      s.q3_ref_rad = q->q3_rad;
      s.bend = pose::bend_regressors(q->q2_rad, q->q3_rad);
      s.part = parts.part_of(g.t_s);
      int which = -1;
      if (inside(rests, g.t_s, which)) {
        s.kind = pose::ModelSample::Kind::kRest;
        s.group = which;
      } else {
        // Slewing with the boom still: every stretch one vote.
        const auto a = timed.at(g.t_s - 0.025), b = timed.at(g.t_s + 0.025);
        if (a && b) {
          const double w1 = pose::wrap_angle(b->q1_rad - a->q1_rad) / 0.05;
          const double w2 = (b->q2_rad - a->q2_rad) / 0.05, w3 = (b->q3_rad - a->q3_rad) / 0.05;
          if (std::abs(w1) > 0.1 && std::abs(w2) < 2.0 * kDeg && std::abs(w3) < 2.0 * kDeg) {
            s.kind = pose::ModelSample::Kind::kSlew;
            if (!slewing) ++slew_group;
            s.group = 100000 + slew_group;
          }
        }
      }
      slewing = s.kind == pose::ModelSample::Kind::kSlew;
      s.in_slew = inside(slews, g.t_s);
      out.push_back(s);
    }
    return out;
  };
  const std::vector<pose::ModelSample> samples = samples_of(runs.nominal);
  if (samples.empty())
    throw std::runtime_error(recording.string() + ": no sample overlaps the CAN reference in time (" + reference_name +
                             ")");
  const std::vector<pose::ModelSample> samples_plain = samples_of(runs.plain);

  // 5. The terms and the final fit.
  pose::PoseModelTerms allowed;
  size_t slew_samples = 0, with_u2 = 0;
  for (const auto& s : samples) {
    slew_samples += s.kind == pose::ModelSample::Kind::kSlew ? 1u : 0u;
    with_u2 += s.valid[2] ? 1u : 0u;
  }
  allowed.lever_arms = slew_samples >= 300;  // 3 s of slewing
  allowed.bend_inner = allowed.bend_outer = rests.size() >= 4;
  allowed.unit2 = with_u2 * 2 >= samples.size();
  pose::PoseCalibration cal = flow::choose_and_fit(samples, samples_plain, allowed, params, base, rests.size(),
                                                   slews.size(), recording.string() + " + " + reference_name, ho);
  for (const auto& s : slews)
    cal.envelope.slew_rate_max_radps = std::max(cal.envelope.slew_rate_max_radps, std::abs(s.rate_radps));
  flow::note_lacks(cal.envelope.q2_min_rad, cal.envelope.q2_max_rad, cal.envelope.q3_min_rad, cal.envelope.q3_max_rad,
                   rests.size(), slews, ho);

  // The sanity checks of issue 12 (the reference and the recording agree;
  // a clock shift named) on the same run, as legacy samples.
  const std::vector<pose::ModelSample>& final_samples = ho.gyros_used ? samples : samples_plain;
  std::vector<pose::PoseSample> legacy;
  for (const auto& s : final_samples) {
    pose::PoseSample p;
    p.t_s = s.t_s;
    p.gamma_rad = s.gamma_rad;
    p.valid = s.valid;
    p.q2_ref_rad = s.q2_ref_rad;
    p.q3_ref_rad = s.q3_ref_rad;
    p.still = s.kind == pose::ModelSample::Kind::kRest;
    legacy.push_back(p);
  }
  try {
    rep.fit = fit_pose_samples(legacy, params);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(recording.string() + " + " + reference_name + ": " + e.what());
  }
  // In sample: every sample with the three angle units.
  flow::report_in_sample(cal, final_samples,
                         [](const pose::ModelSample& s) { return s.valid[3] && s.valid[4] && s.valid[5]; }, rep.fit);
  return rep;
}

std::string keep_level_reference(pose::PoseCalibration& cal, const calibration_files::PipelineInputs& in,
                                 const std::filesystem::path& recording, const std::vector<LevelReading>& readings,
                                 const std::string& levels_name, const pipeline::PipelineParams& pipeline_params,
                                 const std::function<void(const std::string&)>& warn) {
  const auto run = estimate_pass(in, cal, recording, nullptr, pipeline_params);
  std::string note;
  std::vector<std::string> dropped;
  cal.level = level_reference_from_drive(run, readings, levels_name, note, dropped);
  if (warn)
    for (const auto& d : dropped) warn(d);
  cal.notes.push_back(note);
  return note;
}

}  // namespace boomsense::offline
