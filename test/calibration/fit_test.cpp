// Synthetic recovery tests (fixed seeds) of the calibration methods and the
// session checks. Data: synthetic_session.hpp, 6 or 8 poses, 2 units.
#include <gtest/gtest.h>

#include <cmath>

#include "boomsense/calibration/fit.hpp"
#include "error_message.hpp"
#include "synthetic_session.hpp"

namespace cal = boomsense::calibration;
namespace synth = boomsense::calibration::synth;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

synth::SessionSpec small_spec() {
  synth::SessionSpec spec;
  spec.rate_hz = 50.0;
  spec.duration_s = 600.0;
  spec.start_degC = 0.0;
  spec.end_degC = 30.0;
  return spec;
}

cal::PreprocessParams small_pre() {
  cal::PreprocessParams p;
  p.smoothing.window_samples = 501;  // 10 s at 50 Hz
  return p;
}

// Poses of each unit, reduced, for `count` standard poses.
std::vector<std::vector<cal::PoseData>> make_poses(const synth::SessionSpec& spec,
                                                   const std::vector<synth::UnitTruth>& units, size_t count,
                                                   const std::vector<std::vector<synth::PoseDisturbance>>& dist = {}) {
  std::vector<std::vector<cal::PoseData>> out(units.size());
  const auto dirs = synth::standard_poses(count);
  for (size_t p = 0; p < count; ++p) {
    const auto rows = synth::generate_pose(spec, units, dirs[p], p,
                                           p < dist.size() ? dist[p] : std::vector<synth::PoseDisturbance>{});
    const auto split = cal::split_by_serial(rows);
    for (size_t u = 0; u < units.size(); ++u) {
      const auto series = cal::preprocess_unit(units[u].serial, split.at(units[u].serial), small_pre());
      out[u].push_back(cal::reduce_pose(series, "pose" + std::to_string(p) + ".tsv"));
    }
  }
  return out;
}

using synth::max_errors;
std::vector<std::string> names(size_t n) {
  std::vector<std::string> v;
  for (size_t p = 0; p < n; ++p) v.push_back("pose" + std::to_string(p) + ".tsv");
  return v;
}

// What calibrate_unit says when it refuses a unit's poses, recorded in the
// first `files` of names(): "no error" when it takes them.
std::string refusal(uint32_t serial, const std::vector<cal::PoseData>& poses, size_t files) {
  return boomsense::testing::error_message([&] { cal::calibrate_unit(serial, poses, names(files), {}, nullptr); },
                                           "no error");
}
}  // namespace

TEST(RegressionPoints, GivenLinearDriftWithTemperature_ThenPointEqualsLineAtCalibrationTemperature) {
  cal::UnitSeries s;
  for (int i = 0; i < 20000; ++i) {
    const double t = 10.0 + 0.001 * i;  // 10..30 degC
    s.t_s.push_back(i * 0.01);
    s.temp_smooth_degC.push_back(t);
    s.accel_mps2.push_back({0.5 + 0.02 * (t - 20.0), 0.0, 9.81});
    s.gyro_radps.push_back({0.001 * t, 0.0, 0.0});
  }
  s.temp_degC = s.temp_smooth_degC;
  const auto pts = cal::regression_points(s);
  ASSERT_FALSE(pts.empty());
  EXPECT_NEAR(pts.front().temp_degC, 11.0, 1e-9);  // half-degree margin, then the 1-degree grid
  EXPECT_NEAR(pts.back().temp_degC, 29.0, 1e-9);   // data end just below 30
  for (const auto& p : pts) {
    EXPECT_NEAR(p.accel_mps2[0], 0.5 + 0.02 * (p.temp_degC - 20.0), 1e-9);
    EXPECT_NEAR(p.gyro_radps[0], 0.001 * p.temp_degC, 1e-12);
  }
}

TEST(Fit, GivenEightPosesWithoutCrossAxis_WhenEveryMethodFits_ThenTruthRecoveredWithinTargets) {
  const auto spec = small_spec();
  const std::vector<synth::UnitTruth> units = {synth::make_truth(11, 1, false)};
  const auto poses = make_poses(spec, units, 8);
  const auto& up = poses[0];
  for (auto m : {cal::FitMethod::kDesignDocument, cal::FitMethod::kPerTemperatureRobust, cal::FitMethod::kJoint,
                 cal::FitMethod::kJointCrossAxis}) {
    const auto c = cal::fit_calibration(11, up, m, 2.0, 28.0);
    const auto e = max_errors(c, units[0]);
    EXPECT_LT(e.bias_mps2, 0.02) << cal::to_string(m);
    EXPECT_LT(e.gain, 1e-3) << cal::to_string(m);
    EXPECT_LT(e.gyro_radps, 0.05 * kDeg) << cal::to_string(m);
  }
}

TEST(Fit, GivenCrossAxisTruth_WhenJointCrossAxisFits_ThenCrossTermsRecoveredAndHeldOutBetter) {
  const auto spec = small_spec();
  auto truth = synth::make_truth(12, 2, true);
  truth.cross = {0.004, -0.003, 0.0035};
  // Cross-axis terms show only in oblique poses (|C u| is second order in
  // them for axis-aligned gravity): 6 obliques here.
  const auto poses = make_poses(spec, {truth}, 12);
  const auto c = cal::fit_calibration(12, poses[0], cal::FitMethod::kJointCrossAxis, 2.0, 28.0);
  for (size_t i = 0; i < 3; ++i) EXPECT_NEAR(c.accel_cross[i], truth.cross[i], 5e-4) << i;
  const auto e = max_errors(c, truth);
  EXPECT_LT(e.bias_mps2, 0.02);
  EXPECT_LT(e.gain, 1e-3);
  const auto with = cal::heldout_score(12, poses[0], cal::FitMethod::kJointCrossAxis, 2.0, 28.0);
  const auto without = cal::heldout_score(12, poses[0], cal::FitMethod::kJoint, 2.0, 28.0);
  EXPECT_EQ(with.folds, 12u);
  EXPECT_LT(with.heldout_rms_mps2, without.heldout_rms_mps2);
}

TEST(Fit, GivenOneBadPose_WhenRobustAndPlainPerTemperatureFit_ThenRobustStaysCloserToTruth) {
  const auto spec = small_spec();
  const auto truth = synth::make_truth(13, 3, false);
  std::vector<std::vector<synth::PoseDisturbance>> dist(12);
  synth::PoseDisturbance bad;
  bad.accel_offset_mps2 = {0.0, 0.0, 0.3};  // something pressed on the unit in pose 4 (+z)
  dist[4] = {bad};
  const auto poses = make_poses(spec, {truth}, 12, dist);
  const auto plain = max_errors(cal::fit_calibration(13, poses[0], cal::FitMethod::kDesignDocument, 2.0, 28.0), truth);
  const auto robust =
      max_errors(cal::fit_calibration(13, poses[0], cal::FitMethod::kPerTemperatureRobust, 2.0, 28.0), truth);
  EXPECT_LT(robust.bias_mps2, 0.5 * plain.bias_mps2) << plain.bias_mps2 << " " << robust.bias_mps2;
}

TEST(Session, GivenEightGoodPoses_WhenCalibrated_ThenAutoMethodScoresAndResidualsReported) {
  const auto spec = small_spec();
  const auto truth = synth::make_truth(14, 4, true);
  auto poses = make_poses(spec, {truth}, 8);
  std::vector<std::string> warnings;
  const auto files = names(8);
  const auto c = cal::calibrate_unit(14, poses[0], files, {}, [&](const std::string& m) { warnings.push_back(m); });
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  EXPECT_EQ(c.scores.size(), 4u);
  EXPECT_EQ(c.pose_rms_mps2.size(), 8u);
  EXPECT_TRUE(c.method == "joint" || c.method == "joint-cross-axis");
  EXPECT_LE(c.min_degC, 3.0);
  EXPECT_GE(c.max_degC, 27.0);
  const auto e = max_errors(c, truth);
  EXPECT_LT(e.bias_mps2, 0.02);
  EXPECT_LT(e.gyro_radps, 0.05 * kDeg);
}

TEST(Session, GivenFivePoses_ThenErrorNamesUnitAndFiles) {
  const auto poses = make_poses(small_spec(), {synth::make_truth(15, 5)}, 5);
  const std::string m = refusal(15, poses[0], 5);
  EXPECT_NE(m.find("serial 15"), std::string::npos) << m;
  EXPECT_NE(m.find("only 5 distinct"), std::string::npos) << m;
  EXPECT_NE(m.find("pose0.tsv"), std::string::npos) << m;
}

TEST(Session, GivenSevenRecordingsButTwoOfTheSamePose_ThenFewerThanSixDistinctIsAnError) {
  auto poses = make_poses(small_spec(), {synth::make_truth(16, 6)}, 6);
  poses[0][5] = poses[0][4];  // -z recorded twice, no +z... (5 distinct)
  poses[0][5].file = "again.tsv";
  EXPECT_THROW(cal::calibrate_unit(16, poses[0], names(6), {}, nullptr), std::runtime_error);
}

TEST(Session, GivenAUnitThatMovedInOnePose_ThenWarningNamesUnitAndFileAndPoseDropped) {
  std::vector<std::vector<synth::PoseDisturbance>> dist(8);
  synth::PoseDisturbance moved;
  moved.move_at_s = 300.0;
  moved.move_deg = 20.0;
  dist[6] = {moved};
  auto poses = make_poses(small_spec(), {synth::make_truth(17, 7)}, 8, dist);
  std::vector<std::string> warnings;
  const auto c = cal::calibrate_unit(17, poses[0], names(8), {}, [&](const std::string& m) { warnings.push_back(m); });
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("serial 17"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("pose6.tsv"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("moved"), std::string::npos) << warnings[0];
  EXPECT_EQ(c.pose_files.size(), 7u);
}

TEST(Session, GivenTooNarrowTemperatureSweep_ThenErrorNamesUnitAndNarrowestFile) {
  auto spec = small_spec();
  spec.start_degC = 20.0;
  spec.end_degC = 22.5;
  const auto poses = make_poses(spec, {synth::make_truth(18, 8)}, 6);
  const std::string m = refusal(18, poses[0], 6);
  EXPECT_NE(m.find("serial 18"), std::string::npos) << m;
  EXPECT_NE(m.find("temperature range"), std::string::npos) << m;
  EXPECT_NE(m.find(".tsv"), std::string::npos) << m;
}

TEST(Session, GivenAUnitMissingFromOneRecording_ThenWarningNamesUnitAndFile) {
  const auto poses = make_poses(small_spec(), {synth::make_truth(19, 9)}, 7);
  auto files = names(7);
  files.push_back("only_other_units.tsv");
  std::vector<std::string> warnings;
  cal::SessionOptions opt;
  opt.heldout = false;
  cal::calibrate_unit(19, poses[0], files, opt, [&](const std::string& m) { warnings.push_back(m); });
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("serial 19"), std::string::npos);
  EXPECT_NE(warnings[0].find("only_other_units.tsv"), std::string::npos);
}

TEST(Fit, GivenNoiseFreePoses_WhenJointCrossAxisFits_ThenEveryPoseResidualNearZero) {
  auto spec = small_spec();
  spec.accel_noise_mps2 = 0.0;
  spec.gyro_noise_radps = 0.0;
  spec.temp_noise_degC = 0.0;
  const auto truth = synth::make_truth(20, 10, true);
  const auto poses = make_poses(spec, {truth}, 12);
  const auto c = cal::fit_calibration(20, poses[0], cal::FitMethod::kJointCrossAxis, 2.0, 28.0);
  for (const auto& p : poses[0]) {
    const auto r = cal::pose_residual(c, p, 9.81);
    EXPECT_GT(r.points, 20u);
    // Left: int16 quantisation (2.4e-3 m/s^2 steps, averaged) and the
    // piecewise-linear fit of the quadratic truth.
    EXPECT_LT(r.accel_rms_mps2, 2e-3) << p.file;
    EXPECT_LT(r.gyro_rms_radps, 1e-4) << p.file;
  }
}
