#include "boomsense/offline/replay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "boomsense/offline/replay_csv.hpp"
#include "boomsense/protocol/files.hpp"

namespace boomsense::offline {

pipeline::PipelineParams offline_pipeline_params(AttitudeVariant attitude, bool compensate_motion,
                                                 PipelineChoice choice) {
  pipeline::PipelineParams params;
  params.compensate_slew = compensate_motion;
  params.compensate_boom_motion = compensate_motion;
  if (attitude == AttitudeVariant::kPaper) params.attitude = attitude::paper_params();
  if (attitude == AttitudeVariant::kBroad) params.attitude = attitude::improved_params();
  if (choice == PipelineChoice::kDesignDocument) {
    params.attitude = attitude::paper_params();
    params.compensate_slew = params.compensate_boom_motion = false;
    params.filter_start_s = 0.0;
    params.detector = pipeline::DetectorKind::kDesignDocument;
  }
  return params;
}

ReplayFeed::ReplayFeed(pipeline::Pipeline& pipeline, const crane::JointReferenceSeries* reference)
    : pipeline_(pipeline), reference_(reference) {}

void ReplayFeed::push(const protocol::RecordingRow& row) {
  const double recv_s = static_cast<double>(row.recv_time_us) * 1e-6;
  if (summary_.rows == 0) summary_.first_recv_s = recv_s;
  summary_.last_recv_s = std::max(summary_.last_recv_s, recv_s);
  if (reference_ != nullptr) {
    const auto& samples = reference_->samples();
    while (next_reference_ < samples.size() && samples[next_reference_].t_s <= recv_s) {
      pipeline_.push_reference(samples[next_reference_++]);
      ++summary_.references;
    }
  }
  pipeline_.push(row);
  ++summary_.rows;
}

void ReplayFeed::push_path_delay(const protocol::PathDelayComment& c) {
  pipeline_.set_path_delay(c.serial, static_cast<double>(c.min_delay_us) * 1e-6);
  ++summary_.path_delays;
}

void ReplayFeed::finish() { pipeline_.finish(); }

ReplaySummary replay_recording(pipeline::Pipeline& pipeline, const std::filesystem::path& recording,
                               const crane::JointReferenceSeries* reference, const ReplayProgress& progress) {
  protocol::RecordingReader reader(recording);
  ReplayFeed feed(pipeline, reference);
  reader.set_path_delay_sink([&feed](const protocol::PathDelayComment& c) { feed.push_path_delay(c); });
  const double total_bytes = progress ? static_cast<double>(std::filesystem::file_size(recording)) : 0.0;
  while (auto row = reader.next()) {
    feed.push(*row);
    if (progress && (feed.summary().rows & 0xFFFF) == 0)
      progress(feed.summary().rows, total_bytes > 0 ? static_cast<double>(reader.bytes_read()) / total_bytes : 1.0);
  }
  feed.finish();
  if (progress) progress(feed.summary().rows, 1.0);
  if (feed.summary().rows == 0) throw std::runtime_error(recording.string() + ": no frames");
  return feed.summary();
}

std::optional<std::string> describe_dropped(const pipeline::PipelineStats& stats,
                                            const std::filesystem::path& recording) {
  const uint64_t dropped = stats.out_of_order + stats.rejected_time + stats.rejected_non_finite;
  if (dropped == 0) return std::nullopt;
  return recording.string() + ": " + std::to_string(dropped) + " of " + std::to_string(stats.rows) +
         " frames not used: " + std::to_string(stats.out_of_order) + " out of order (device counter), " +
         std::to_string(stats.rejected_time) + " whose receive time went back (a clock step?), " +
         std::to_string(stats.rejected_non_finite) + " not finite";
}

void require_angle_units(const pipeline::Pipeline& pipeline, const crane::CraneConfig& crane,
                         const std::filesystem::path& recording) {
  for (int unit = 3; unit <= 5; ++unit) {
    if (pipeline.unit(unit).frames > 0) continue;
    const auto it = crane.serial_by_unit.find(unit);
    throw std::runtime_error(
        recording.string() + ": no frames from unit " + std::to_string(unit) +
        (it == crane.serial_by_unit.end() ? " (not in [units])" : " (serial " + std::to_string(it->second) + ")") +
        ", which the joint angles need");
  }
}

namespace {
constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
}  // namespace

std::vector<RezeroSample> estimate_pass(const calibration_files::PipelineInputs& in,
                                        const std::optional<pose::PoseCalibration>& pose,
                                        const std::filesystem::path& recording,
                                        const crane::JointReferenceSeries* reference, pipeline::PipelineParams params) {
  params.detect_impacts = false;
  pipeline::Pipeline pipe(in.crane, in.imu, pose, std::nullopt, params);
  std::vector<RezeroSample> run;
  pipe.on_angles = [&](const pipeline::AngleOutput& o) {
    if (std::isnan(o.q2_rad)) return;
    run.push_back({o.t_s, o.q2_rad, o.q3_rad, o.q1_rate_radps, o.q2_rate_radps, o.q3_rate_radps, o.gamma_rad[5],
                   o.gamma_valid[5]});
  };
  replay_recording(pipe, recording, reference);
  require_angle_units(pipe, in.crane, recording);
  std::sort(run.begin(), run.end(), [](const RezeroSample& a, const RezeroSample& b) { return a.t_s < b.t_s; });
  return run;
}

ReplayResult run_replay(const calibration_files::PipelineInputs& in, const std::filesystem::path& calib_dir,
                        const ReplayJob& job, const ReplayProgress& progress) {
  if (!job.angles_csv.empty() && !in.pose)
    throw std::runtime_error(calibration_files::pose_calibration_path(calib_dir).string() +
                             ": missing (run `boomsense calib pose` first); --angles needs it");
  if (!job.impacts_csv.empty() && !in.impacts)
    throw std::runtime_error(calibration_files::impact_calibration_path(calib_dir).string() +
                             ": missing (run `boomsense calib impacts` first); --impacts needs it");
  protocol::refuse_shared_outputs({{"the angles output", job.angles_csv}, {"the impacts output", job.impacts_csv}});
  ReplayResult result;
  std::optional<pose::PoseCalibration> pose_cal = in.pose;
  if (job.levels != nullptr) {
    const std::string pose_path = calibration_files::pose_calibration_path(calib_dir).string();
    if (!in.pose)
      throw std::runtime_error(pose_path + ": missing (run `boomsense calib pose --levels` first); --levels needs it");
    if (!in.pose->level)
      throw std::runtime_error(pose_path +
                               ": holds no level reference: --levels re-zeroes the angles of a calibration made with "
                               "`calib pose --levels`, or with `--can` and `--levels` together");
    // Pass 1: the estimate at each reading; nothing is written.
    const auto run = estimate_pass(in, in.pose, job.recording, job.reference, job.params);
    result.rezero = rezero_from_levels(run, *job.levels, *in.pose->level, job.levels_name);
    pose_cal = rezeroed(*in.pose, *result.rezero);
  }
  std::optional<CsvOutputFile> angles, impacts;
  if (!job.angles_csv.empty())
    angles.emplace(job.angles_csv, job.angle_quality ? kAnglesQualityCsvHeader : kAnglesCsvHeader, job.inputs);
  if (!job.impacts_csv.empty()) impacts.emplace(job.impacts_csv, kImpactsCsvHeader, job.inputs);

  pipeline::PipelineParams params = job.params;
  params.detect_impacts = in.impacts.has_value();
  pipeline::Pipeline pipe(in.crane, in.imu, pose_cal, in.impacts, params);
  pipe.on_angles = [&](const pipeline::AngleOutput& o) {
    if (std::isnan(o.q2_rad)) return;
    ++result.angle_rows;
    result.q2_extrapolated += o.q2_extrapolated ? 1u : 0u;
    result.q3_extrapolated += o.q3_extrapolated ? 1u : 0u;
    result.q2_min_deg = std::min(result.q2_min_deg, o.q2_rad * kDegPerRad);
    result.q2_max_deg = std::max(result.q2_max_deg, o.q2_rad * kDegPerRad);
    result.q3_min_deg = std::min(result.q3_min_deg, o.q3_rad * kDegPerRad);
    result.q3_max_deg = std::max(result.q3_max_deg, o.q3_rad * kDegPerRad);
    if (angles)
      angles->write_row(job.angle_quality ? format_angles_quality_row(nearest_us(o.t_s), o.q2_rad, o.q3_rad,
                                                                      o.q2_extrapolated, o.q3_extrapolated)
                                          : format_angles_row(nearest_us(o.t_s), o.q2_rad, o.q3_rad));
    if (job.reference != nullptr) {
      if (const auto r = job.reference->at(o.t_s)) {
        result.q2_error_deg.push_back((o.q2_rad - r->q2_rad) * kDegPerRad);
        result.q3_error_deg.push_back((o.q3_rad - r->q3_rad) * kDegPerRad);
      }
    }
  };
  pipe.on_impact = [&](const pipeline::ImpactOutput& o) {
    ++result.impact_rows;
    if (impacts)
      impacts->write_row(format_impact_row(nearest_us(o.event.time_s), o.event.primary_unit,
                                                   o.location.span, o.location.position, o.event.magnitude_mps2));
  };
  result.run = replay_recording(pipe, job.recording, job.reference, progress);
  if (angles) require_angle_units(pipe, in.crane, job.recording);
  result.stats = pipe.stats();
  if (angles) angles->commit();
  if (impacts) impacts->commit();
  return result;
}

}  // namespace boomsense::offline
