#include "boomsense/offline/pose_drive.hpp"

#include "pose_drive_internal.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace boomsense::offline {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// RMSE of the estimated q2 against the reference read `shift_s` later (linear
// between the samples' own reference values; points without a neighbour
// within 0.05 s on both sides are skipped) [deg]. NaN with too few points.
double q2_rmse_with_shift(const std::vector<pose::PoseSample>& samples, const std::vector<double>& q2_est_rad,
                          const std::vector<size_t>& index, double shift_s) {
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k < index.size(); ++k) {
    const double t = samples[index[k]].t_s + shift_s;
    const auto it = std::lower_bound(samples.begin(), samples.end(), t,
                                     [](const pose::PoseSample& s, double v) { return s.t_s < v; });
    if (it == samples.begin() || it == samples.end()) continue;
    const auto& b = *it;
    const auto& a = *(it - 1);
    if (b.t_s - t > 0.05 || t - a.t_s > 0.05) continue;
    const double w = b.t_s > a.t_s ? (t - a.t_s) / (b.t_s - a.t_s) : 0.0;
    const double ref = a.q2_ref_rad + w * (b.q2_ref_rad - a.q2_ref_rad);
    const double e = pose::wrap_angle(q2_est_rad[k] - ref) / kDeg;
    sum += e * e;
    ++n;
  }
  return n >= 10 ? std::sqrt(sum / static_cast<double>(n)) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

PoseSampleCollector::PoseSampleCollector(pipeline::Pipeline& pipeline, const crane::JointReferenceSeries& reference,
                                         PoseDriveParams params)
    : pipeline_(pipeline), reference_(reference), params_(std::move(params)) {
  pipeline.on_angles = [this](const pipeline::AngleOutput& o) { on_angles(o); };
}

void PoseSampleCollector::on_angles(const pipeline::AngleOutput& o) {
  const auto r = reference_.at(o.t_s);
  if (!r) {
    ++outside_reference_;
    return;
  }
  pose::PoseSample s;
  s.t_s = o.t_s;
  s.gamma_rad = o.gamma_rad;
  for (int k = 2; k <= 5; ++k) s.valid[static_cast<size_t>(k)] = o.gamma_valid[static_cast<size_t>(k)];
  s.q2_ref_rad = r->q2_rad;
  s.q3_ref_rad = r->q3_rad;
  // Still: the reference says no joint moved over [t - settle, t + after]
  // (sampled every 0.1 s; a gap in the reference is not still).
  s.still = true;
  std::array<double, 4> lo{1e9, 1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9, -1e9};
  for (double dt = -params_.settle_s; dt <= params_.still_after_s + 1e-9; dt += 0.1) {
    const auto q = reference_.at(o.t_s + dt);
    if (!q) {
      s.still = false;
      break;
    }
    const std::array<double, 4> v{q->q1_rad, q->q2_rad, q->q3_rad, q->q4_m};
    for (size_t k = 0; k < 4; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  const double limit = params_.still_travel_deg * kDeg;
  s.still = s.still && hi[0] - lo[0] < limit && hi[1] - lo[1] < limit && hi[2] - lo[2] < limit && hi[3] - lo[3] < 0.005;
  samples_.push_back(s);
}

GyroAxisCollector::GyroAxisCollector(pipeline::Pipeline& pipeline, const crane::JointReferenceSeries& reference,
                                     PoseDriveParams params)
    : reference_(reference), params_(std::move(params)), fits_(params_.ecu_latencies_s.size()) {
  for (auto& per_lag : fits_)
    for (int k = 2; k <= 5; ++k) per_lag[static_cast<size_t>(k)].emplace(k != 5);  // unit 5 rides no joint but the slew
  pipeline.on_unit_sample = [this](int unit, double t_s, const Eigen::Vector3d&, const Eigen::Vector3d& gyro) {
    on_sample(unit, t_s, gyro);
  };
}

void GyroAxisCollector::on_sample(int unit, double t_s, const Eigen::Vector3d& gyro) {
  if (unit < 2 || unit > 5) return;
  Window& w = windows_[static_cast<size_t>(unit)];
  const double dt = t_s - w.last_s;
  if (!w.open || dt <= 0 || dt > 0.05) {  // the start, or a gap: a new window
    w = {true, t_s, t_s, Eigen::Vector3d::Zero()};
    return;
  }
  w.integral += gyro * dt;
  w.last_s = t_s;
  if (w.last_s - w.start_s >= params_.gyro_window_s) {
    close(unit, w);
    w = {true, t_s, t_s, Eigen::Vector3d::Zero()};
  }
}

void GyroAxisCollector::close(int unit, const Window& w) {
  const double length = w.last_s - w.start_s;
  if (length < 0.5 * params_.gyro_window_s) return;
  for (size_t l = 0; l < params_.ecu_latencies_s.size(); ++l) {
    const auto q0 = reference_.at(w.start_s + params_.ecu_latencies_s[l]);
    const auto q1 = reference_.at(w.last_s + params_.ecu_latencies_s[l]);
    if (!q0 || !q1) continue;
    // Unit 4 rides the lift; units 2 and 3 the lift and the transfer (parallel axes).
    const auto angle = [unit](const crane::JointState& q) { return unit == 4 ? q.q2_rad : q.q2_rad + q.q3_rad; };
    fits_[l][static_cast<size_t>(unit)]->add(w.integral, angle(*q1) - angle(*q0),
                                             pose::wrap_angle(q1->q1_rad - q0->q1_rad), 0.5 * (angle(*q0) + angle(*q1)),
                                             length);
  }
}

GyroAxisCollector::Result GyroAxisCollector::result() const {
  size_t best = 0;
  double best_sum = std::numeric_limits<double>::infinity();
  for (size_t l = 0; l < fits_.size(); ++l) {
    double sum = 0;
    int fitted = 0;
    for (int k = 2; k <= 5; ++k) {
      std::string why;
      if (const auto g = fits_[l][static_cast<size_t>(k)]->fit(params_.gyro_fit, why)) {
        sum += g->residual_radps * g->residual_radps;
        ++fitted;
      }
    }
    if (fitted > 0 && sum < best_sum) {
      best_sum = sum;
      best = l;
    }
  }
  Result r;
  if (fits_.empty()) return r;
  r.latency_s = params_.ecu_latencies_s[best];
  for (int k = 2; k <= 5; ++k) {
    UnitResult& u = r.units[static_cast<size_t>(k)];
    u.fit = fits_[best][static_cast<size_t>(k)]->fit(params_.gyro_fit, u.why_not);
  }
  return r;
}

PoseFitReport fit_pose_samples(const std::vector<pose::PoseSample>& samples, const PoseDriveParams& params) {
  PoseFitReport rep;
  rep.samples = samples.size();
  rep.still_samples = static_cast<size_t>(
      std::count_if(samples.begin(), samples.end(), [](const pose::PoseSample& s) { return s.still; }));
  rep.used = params.method;
  if (params.method == pose::PoseFitMethod::kRobust && rep.still_samples < params.min_still_samples) {
    // Too few rests in the drive for the robust fit: the design document's
    // means over the whole drive instead.
    rep.used = pose::PoseFitMethod::kDesignDocument;
    rep.fell_back = true;
  }
  rep.calibration = pose::fit_pose_calibration(samples, rep.used);
  const auto errors = [&](const pose::PoseCalibration& cal, std::vector<double>& e2, std::vector<double>& e3) {
    e2.clear();
    e3.clear();
    for (const auto& s : samples) {
      if (!(s.valid[3] && s.valid[4] && s.valid[5])) continue;  // a filter not started yet
      const pose::JointAngles q =
          pose::estimate_joint_angles(cal, s.gamma_rad[3], s.gamma_rad[4], s.gamma_rad[5],
                                      s.valid[2] ? std::optional<double>(s.gamma_rad[2]) : std::nullopt);
      e2.push_back(pose::wrap_angle(q.q2_rad - s.q2_ref_rad) / kDeg);
      e3.push_back(pose::wrap_angle(q.q3_rad - s.q3_ref_rad) / kDeg);
    }
  };
  std::vector<double> e2, e3;
  rep.q3_rmse_with_unit2_deg = rep.q3_rmse_without_unit2_deg = std::numeric_limits<double>::quiet_NaN();
  if (rep.calibration.beta3_unit2_rad) {
    // Unit 2 rides the telescope: its acceleration along the boom and its arm
    // in a slew depend on the extension, which nothing compensates when the
    // extension is unknown; it joins q3 only where it makes the drive better.
    pose::PoseCalibration without = rep.calibration;
    without.beta3_unit2_rad.reset();
    errors(rep.calibration, e2, e3);
    rep.q3_rmse_with_unit2_deg = timing::compute_error_stats(e3).rmse;
    errors(without, e2, e3);
    rep.q3_rmse_without_unit2_deg = timing::compute_error_stats(e3).rmse;
    rep.unit2_used = rep.q3_rmse_with_unit2_deg < params.unit2_gain * rep.q3_rmse_without_unit2_deg;
    if (!rep.unit2_used) rep.calibration.beta3_unit2_rad.reset();
  }
  errors(rep.calibration, e2, e3);
  rep.q2_error_deg = timing::compute_error_stats(e2);
  rep.q3_error_deg = timing::compute_error_stats(e3);

  // Does the reference run on another clock? The fitted q2 against the
  // reference read earlier or later: a shift that halves the error is one.
  std::vector<double> q2_est;
  std::vector<size_t> index;
  for (size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    if (!(s.valid[3] && s.valid[4] && s.valid[5])) continue;
    q2_est.push_back(
        pose::estimate_joint_angles(rep.calibration, s.gamma_rad[3], s.gamma_rad[4], s.gamma_rad[5], std::nullopt)
            .q2_rad);
    index.push_back(i);
  }
  const bool chronological =
      std::is_sorted(samples.begin(), samples.end(),
                     [](const pose::PoseSample& a, const pose::PoseSample& b) { return a.t_s < b.t_s; });
  if (chronological && params.reference_shift_step_s > 0) {
    const double at_zero = q2_rmse_with_shift(samples, q2_est, index, 0.0);
    double best = at_zero, best_shift = 0.0;
    const int steps = static_cast<int>(std::floor(params.max_reference_shift_s / params.reference_shift_step_s));
    for (int k = -steps; k <= steps; ++k) {
      const double r = q2_rmse_with_shift(samples, q2_est, index, k * params.reference_shift_step_s);
      if (r < best) {
        best = r;
        best_shift = k * params.reference_shift_step_s;
      }
    }
    if (std::isfinite(at_zero) && std::abs(best_shift) >= 0.1 && best < 0.5 * at_zero) {
      rep.reference_shift_s = best_shift;
      rep.q2_rmse_at_shift_deg = best;
    }
  }

  const double worst = std::max(rep.q2_error_deg.rmse, rep.q3_error_deg.rmse);
  if (!(worst <= params.max_in_sample_rmse_deg)) {
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  "the fitted angles miss the reference by %.2f deg (q2) and %.2f deg (q3) RMSE on the drive itself "
                  "(more than %.2f): the reference and the recording disagree",
                  rep.q2_error_deg.rmse, rep.q3_error_deg.rmse, params.max_in_sample_rmse_deg);
    std::string why = msg;
    if (rep.reference_shift_s) {
      std::snprintf(msg, sizeof msg, "; read %.2f s %s, the reference fits with %.2f deg: check the clocks",
                    std::abs(*rep.reference_shift_s), *rep.reference_shift_s > 0 ? "later" : "earlier",
                    rep.q2_rmse_at_shift_deg);
      why += msg;
    } else {
      why += " (another drive's log? a joint's sign or unit?)";
    }
    throw std::runtime_error(why + "; nothing written");
  }
  return rep;
}

void take_fitted_gyros(const GyroAxisCollector::Result& gyros, pose::PoseCalibration& cal,
                       const std::function<void(const std::string&)>& warn, const std::string& against,
                       const std::string& instead) {
  for (int k = 2; k <= 5; ++k) {
    const auto& u = gyros.units[static_cast<size_t>(k)];
    if (u.fit)
      cal.gyro[static_cast<size_t>(k)] = u.fit;
    else if (warn)
      warn("unit " + std::to_string(k) + ": gyro not fitted" + against + " (" + u.why_not + ")" + instead);
  }
}

namespace {

// Issue 12's fit: every term, the betas by per-rest medians (also the
// design document's pipeline, with its means).
PoseDriveReport fit_pose_drive_all_terms(const calibration_files::PipelineInputs& in,
                                         const std::filesystem::path& recording,
                                         const crane::JointReferenceSeries& reference,
                                         const std::string& reference_name, const PoseDriveParams& params,
                                         const pipeline::PipelineParams& pipeline_params,
                                         const std::function<void(const std::string&)>& warn,
                                         const ReplayProgress& progress) {
  pipeline::PipelineParams pp = pipeline_params;
  pp.detect_impacts = false;
  PoseDriveReport rep;
  // Pass 1: the gyros against the reference.
  pose::PoseCalibration gyro_only;
  gyro_only.angles_fitted = false;
  if (params.fit_gyros) {
    pipeline::Pipeline pass1(in.crane, in.imu, std::nullopt, std::nullopt, pp);
    GyroAxisCollector gyros(pass1, reference, params);
    replay_recording(pass1, recording, &reference, progress);
    rep.gyros = gyros.result();
    rep.gyros_fitted = true;
    take_fitted_gyros(rep.gyros, gyro_only, warn, "",
                      "; its gyro is used as calibrated and its axis as Table 2 says");
  }
  // Pass 2: the gammas with the gyros corrected and the measured axes; the
  // reference pose drives the motion compensation meanwhile.
  pipeline::Pipeline pipe(in.crane, in.imu, gyro_only, std::nullopt, pp);
  PoseSampleCollector collector(pipe, reference, params);
  replay_recording(pipe, recording, &reference, progress);
  require_angle_units(pipe, in.crane, recording);
  if (collector.samples().empty())
    throw std::runtime_error(recording.string() + ": no sample overlaps the CAN reference in time (" + reference_name +
                             ")");
  rep.outside_reference = collector.outside_reference();
  rep.stats = pipe.stats();
  if (const auto what = describe_dropped(rep.stats, recording); what && warn) warn(*what);
  const auto& samples = collector.samples();
  const auto still = static_cast<size_t>(
      std::count_if(samples.begin(), samples.end(), [](const pose::PoseSample& s) { return s.still; }));
  if (params.method == pose::PoseFitMethod::kRobust && still < params.min_still_samples && warn)
    warn(recording.string() + ": only " + std::to_string(still) + " still samples (" +
         std::to_string(params.min_still_samples) +
         " needed for the robust fit; pause 3-5 s between motions); using the design document's means over all " +
         std::to_string(samples.size()) + " samples");
  try {
    rep.fit = fit_pose_samples(collector.samples(), params);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(recording.string() + " + " + reference_name + ": " + e.what());
  }
  if (rep.fit.reference_shift_s && warn) {
    char msg[300];
    std::snprintf(msg, sizeof msg,
                  "the reference fits the drive better read %.2f s %s (q2 %.2f deg RMSE against %.2f): its clock and "
                  "the recording's disagree; the calibration was fitted as the times stand",
                  std::abs(*rep.fit.reference_shift_s), *rep.fit.reference_shift_s > 0 ? "later" : "earlier",
                  rep.fit.q2_rmse_at_shift_deg, rep.fit.q2_error_deg.rmse);
    warn(reference_name + ": " + msg);
  }
  rep.fit.calibration.gyro = gyro_only.gyro;
  return rep;
}

}  // namespace

PoseDriveReport fit_pose_drive(const calibration_files::PipelineInputs& in, const std::filesystem::path& recording,
                               const crane::JointReferenceSeries& reference, const std::string& reference_name,
                               const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                               const std::function<void(const std::string&)>& warn, const ReplayProgress& progress) {
  if (params.heldout && params.fit_gyros && params.method == pose::PoseFitMethod::kRobust)
    return fit_pose_drive_heldout(in, recording, reference, reference_name, params, pipeline_params, warn, progress);
  return fit_pose_drive_all_terms(in, recording, reference, reference_name, params, pipeline_params, warn, progress);
}

}  // namespace boomsense::offline
