#include "boomsense/offline/pose_drive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace boomsense::offline {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}  // namespace

PoseSampleCollector::PoseSampleCollector(pipeline::Pipeline& pipeline, const crane::JointReferenceSeries& reference,
                                         PoseDriveParams params)
    : pipeline_(pipeline), reference_(reference), params_(params) {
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
  for (int k = 2; k <= 5; ++k) s.valid[static_cast<size_t>(k)] = pipeline_.unit(k).frames > 0;
  s.q2_ref_rad = r->q2_rad;
  s.q3_ref_rad = r->q3_rad;
  // Still: the attitude filters of units 3-5 at rest and the reference
  // joints not moving over +-still_span_s.
  const auto before = reference_.at(o.t_s - params_.still_span_s), after = reference_.at(o.t_s + params_.still_span_s);
  const double limit = params_.still_rate_degps * kDeg;  // rad per second over the 1 s span
  s.still = o.still && before && after && std::abs(after->q1_rad - before->q1_rad) < limit &&
            std::abs(after->q2_rad - before->q2_rad) < limit && std::abs(after->q3_rad - before->q3_rad) < limit;
  samples_.push_back(s);
}

PoseFitReport fit_pose_samples(const std::vector<pose::PoseSample>& samples, const PoseDriveParams& params) {
  PoseFitReport rep;
  rep.samples = samples.size();
  rep.still_samples =
      static_cast<size_t>(std::count_if(samples.begin(), samples.end(), [](const pose::PoseSample& s) { return s.still; }));
  rep.used = params.method;
  if (params.method == pose::PoseFitMethod::kRobust && rep.still_samples < params.min_still_samples) {
    // Too few rests in the drive for the robust fit: the design document's
    // means over the whole drive instead.
    rep.used = pose::PoseFitMethod::kDesignDocument;
    rep.fell_back = true;
  }
  rep.calibration = pose::fit_pose_calibration(samples, rep.used);
  std::vector<double> e2, e3;
  for (const auto& s : samples) {
    const pose::JointAngles q =
        pose::estimate_joint_angles(rep.calibration, s.gamma_rad[3], s.gamma_rad[4], s.gamma_rad[5],
                                    s.valid[2] ? std::optional<double>(s.gamma_rad[2]) : std::nullopt);
    e2.push_back(pose::wrap_angle(q.q2_rad - s.q2_ref_rad) / kDeg);
    e3.push_back(pose::wrap_angle(q.q3_rad - s.q3_ref_rad) / kDeg);
  }
  rep.q2_error_deg = timing::compute_error_stats(e2);
  rep.q3_error_deg = timing::compute_error_stats(e3);
  return rep;
}

PoseDriveReport fit_pose_drive(const pipeline::PipelineInputs& in, const std::filesystem::path& recording,
                               const crane::JointReferenceSeries& reference, const std::string& reference_name,
                               const PoseDriveParams& params, const pipeline::PipelineParams& pipeline_params,
                               const std::function<void(const std::string&)>& warn, const ReplayProgress& progress) {
  pipeline::PipelineParams pp = pipeline_params;
  pp.detect_impacts = false;
  // No pose calibration yet: the pipeline gives gammas; the reference pose
  // drives the slew compensation meanwhile.
  pipeline::Pipeline pipe(in.crane, in.imu, std::nullopt, std::nullopt, pp);
  PoseSampleCollector collector(pipe, reference, params);
  replay_recording(pipe, recording, &reference, progress);
  require_angle_units(pipe, in.crane, recording);
  if (collector.samples().empty())
    throw std::runtime_error(recording.string() + ": no sample overlaps the CAN reference in time (" + reference_name +
                             ")");
  PoseDriveReport rep;
  rep.outside_reference = collector.outside_reference();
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
  return rep;
}

}  // namespace boomsense::offline
