// offline/: the replay component, the pose-fit and impact-pairing library
// functions behind `calib pose` / `calib impacts`, and the CSV readers.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/offline/csv_files.hpp"
#include "boomsense/offline/impact_session.hpp"
#include "boomsense/offline/pose_drive.hpp"
#include "boomsense/offline/replay.hpp"
#include "error_message.hpp"
#include "slurp.hpp"
#include "synthetic_crane.hpp"
#include "test_dir.hpp"

namespace bo = boomsense::offline;
namespace bp = boomsense::pipeline;
namespace cf = boomsense::calibration_files;
namespace fs = std::filesystem;
using boomsense::crane::JointReference;
using boomsense::crane::JointReferenceSeries;
using boomsense::crane::JointState;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

fs::path temp_dir() { return boomsense::testing::fresh_test_dir("boomsense-offline-test-"); }

using boomsense::testing::error_message;
using boomsense::testing::slurp;

JointState pose_at(double q2_deg, double q3_deg, double q4_m = 2.5) {
  JointState q;
  q.q2_rad = q2_deg * kDeg;
  q.q3_rad = q3_deg * kDeg;
  q.q4_m = q4_m;
  return q;
}

cf::PipelineInputs synthetic_inputs(bool with_pose) {
  cf::PipelineInputs in;
  in.crane = boomsense::testing::synthetic_crane_config();
  if (with_pose) in.pose = boomsense::pose::PoseCalibration{};
  return in;
}

}  // namespace

TEST(ReplayFeed, GivenReferenceSamplesWhenRowsPassTheirTimesThenEachIsPushedOnceBeforeThatRow) {
  const boomsense::testing::SyntheticCrane crane;
  bp::Pipeline pipe(crane.config, {}, std::nullopt, std::nullopt);
  const double t0 = static_cast<double>(crane.epoch_us) * 1e-6;
  JointReference a, b, c;
  a.t_s = t0 + 0.0001, a.q.q4_m = 3.0;
  b.t_s = t0 + 0.0015, b.q.q4_m = 3.5;
  c.t_s = t0 + 9.0, c.q.q4_m = 4.0;
  const JointReferenceSeries reference({a, b, c});
  bo::ReplayFeed feed(pipe, &reference);
  // GIVEN rows received at +0.5 ms and +1.5 ms (delay 0.5 ms after samples at 0 and 1 ms)
  feed.push(crane.row(3, 0.0, pose_at(10, -20)));
  // THEN the reference before the first row's receive time is in, the later not yet
  EXPECT_DOUBLE_EQ(pipe.current_pose().q4_m, 3.0);
  feed.push(crane.row(3, 0.001, pose_at(10, -20)));
  EXPECT_DOUBLE_EQ(pipe.current_pose().q4_m, 3.5) << "a sample at exactly the receive time is due";
  feed.finish();
  EXPECT_EQ(feed.summary().rows, 2u);
  EXPECT_EQ(feed.summary().references, 2u) << "the sample after the last row is never pushed";
  EXPECT_DOUBLE_EQ(feed.summary().first_recv_s, t0 + 0.0005);
}

TEST(RunReplay, GivenAStillCraneWhenReplayedThenACsvHasTheContractHeaderAndOneRowPerGridStep) {
  const fs::path dir = temp_dir();
  const boomsense::testing::SyntheticCrane crane;
  boomsense::testing::write_recording(dir / "rec.tsv", crane.rows(2.0, [](double) { return pose_at(15, -40); }));
  bo::ReplayJob job;
  job.recording = dir / "rec.tsv";
  job.angles_csv = dir / "a.csv";
  job.inputs = {job.recording};
  const bo::ReplayResult r = bo::run_replay(synthetic_inputs(true), dir, job);
  EXPECT_EQ(r.run.rows, 12000u);
  const std::string text = slurp(dir / "a.csv");
  ASSERT_EQ(text.rfind("time_s,q2_deg,q3_deg\n", 0), 0u) << text.substr(0, 80);
  // THEN every row is on the 10 ms grid, exactly, in microseconds
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);
  uint64_t rows = 0;
  while (std::getline(lines, line)) {
    const std::string us = line.substr(line.find('.') + 1, 6);
    EXPECT_EQ(std::stoi(us) % 10000, 0) << line;
    ++rows;
  }
  EXPECT_EQ(rows, r.angle_rows);
  // 2 s at 100 Hz, less the filters' start from their first 0.2 s
  // (PipelineParams::filter_start_s) and the grid's first watermark
  EXPECT_GT(rows, 170u);
  for (const auto& entry : fs::directory_iterator(dir))  // no temporary left (a.csv.tmp-PID-N)
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
  fs::remove_all(dir);
}

namespace {
// A.csv's rows split at the commas, the header dropped.
std::vector<std::vector<std::string>> csv_rows(const fs::path& path) {
  std::istringstream lines(slurp(path));
  std::string line;
  std::getline(lines, line);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(lines, line)) {
    std::vector<std::string> fields;
    std::istringstream cells(line);
    for (std::string f; std::getline(cells, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}
}  // namespace

namespace {
// A job that replays DIR/rec.tsv into DIR/ANGLES.
bo::ReplayJob angles_job(const fs::path& dir, const std::string& angles) {
  bo::ReplayJob job;
  job.recording = dir / "rec.tsv";
  job.angles_csv = dir / angles;
  job.inputs = {job.recording};
  return job;
}

// A.csv's mean q2 and q3 over its rows.
std::pair<double, double> mean_angles(const fs::path& path) {
  double q2 = 0, q3 = 0;
  const auto rows = csv_rows(path);
  for (const auto& f : rows) q2 += std::stod(f[1]), q3 += std::stod(f[2]);
  return {q2 / static_cast<double>(rows.size()), q3 / static_cast<double>(rows.size())};
}

bo::LevelReading level_reading(double t_s, int segment, double deg) {
  bo::LevelReading r;
  r.t_s = t_s, r.segment = segment, r.inclination_deg = deg, r.line = segment;
  return r;
}
}  // namespace

TEST(RunReplay, GivenAngleQualityThenEachRowSaysWhetherItsJointLiesOutsideTheCalibratedEnvelope) {
  const fs::path dir = temp_dir();
  const boomsense::testing::SyntheticCrane crane;
  // GIVEN a drive that raises the lift by 20 deg at one transfer angle
  boomsense::testing::write_recording(dir / "rec.tsv",
                                      crane.rows(3.0, [](double t) { return pose_at(15 + 20 * t / 3, -40); }));
  cf::PipelineInputs in = synthetic_inputs(true);
  bo::ReplayJob job = angles_job(dir, "plain.csv");
  bo::run_replay(in, dir, job);
  const auto plain = csv_rows(dir / "plain.csv");
  ASSERT_GT(plain.size(), 250u);
  double q2_lo = 1e9, q2_hi = -1e9, q3_lo = 1e9, q3_hi = -1e9;
  for (const auto& f : plain) {
    q2_lo = std::min(q2_lo, std::stod(f[1])), q2_hi = std::max(q2_hi, std::stod(f[1]));
    q3_lo = std::min(q3_lo, std::stod(f[2])), q3_hi = std::max(q3_hi, std::stod(f[2]));
  }
  ASSERT_GT(q2_hi - q2_lo, 10.0);
  // AND a calibration whose envelope held the upper half of those lift
  // estimates and every transfer estimate
  const double q2_edge = 0.5 * (q2_lo + q2_hi);
  auto& env = in.pose->envelope;
  env.known = true;
  env.margin_rad = 0.0;
  env.q2_min_rad = q2_edge * kDeg, env.q2_max_rad = (q2_hi + 10) * kDeg;
  env.q3_min_rad = (q3_lo - 10) * kDeg, env.q3_max_rad = (q3_hi + 10) * kDeg;
  env.slew_rate_max_radps = 1.0;
  // WHEN replayed with the quality columns
  job.angles_csv = dir / "a.csv";
  job.angle_quality = true;
  const bo::ReplayResult r = bo::run_replay(in, dir, job);
  // THEN the header names them after the contract's three columns, which are unchanged,
  ASSERT_EQ(slurp(dir / "a.csv").rfind("time_s,q2_deg,q3_deg,q2_quality,q3_quality\n", 0), 0u);
  const auto rows = csv_rows(dir / "a.csv");
  ASSERT_EQ(rows.size(), plain.size());
  // AND a row's lift is "extrapolated" exactly where it lies below the envelope, its transfer "ok"
  uint64_t extrapolated = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 5u);
    EXPECT_EQ((std::vector<std::string>(rows[i].begin(), rows[i].begin() + 3)), plain[i]);
    const double q2 = std::stod(rows[i][1]);
    extrapolated += rows[i][3] == "extrapolated" ? 1u : 0u;
    if (std::abs(q2 - q2_edge) > 1e-3) {
      EXPECT_EQ(rows[i][3], q2 < q2_edge ? "extrapolated" : "ok") << i;
    }
    EXPECT_EQ(rows[i][4], "ok") << i;
  }
  EXPECT_EQ(extrapolated, r.q2_extrapolated);
  EXPECT_GT(extrapolated, rows.size() / 4);
  EXPECT_LT(extrapolated, rows.size() * 3 / 4);
  fs::remove_all(dir);
}

TEST(RunReplay, GivenThisSessionsLevelReadingsThenTheAnglesAgreeWithThemAndAnEcuCalibrationIsRefused) {
  const fs::path dir = temp_dir();
  const boomsense::testing::SyntheticCrane crane;
  boomsense::testing::write_recording(dir / "rec.tsv", crane.rows(3.0, [](double) { return pose_at(15, -40); }));
  cf::PipelineInputs in = synthetic_inputs(true);  // betas 0: the estimate is off by the clamps' angles
  bo::ReplayJob job = angles_job(dir, "plain.csv");
  bo::run_replay(in, dir, job);
  const auto plain = mean_angles(dir / "plain.csv");
  // GIVEN a level read at 1.5 s on both segments (a level zeroed on the column)
  const double t = static_cast<double>(crane.epoch_us) * 1e-6 + 1.5;
  const std::vector<bo::LevelReading> levels = {level_reading(t, 2, 15.0), level_reading(t, 3, 15.0 - 40.0 + 90.0)};
  job.levels = &levels;
  job.levels_name = "levels.csv";
  job.angles_csv = dir / "a.csv";
  // WHEN the calibration is an ECU's (no level reference) THEN refused before anything is written
  const std::string e = boomsense::testing::error_message([&] { bo::run_replay(in, dir, job); });
  EXPECT_NE(e.find("pose.json: holds no level reference"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(dir / "a.csv"));
  // WHEN it is a level calibration THEN the angles agree with the readings
  in.pose->level = boomsense::pose::PoseCalibration::LevelReference{false, 0.0};
  const bo::ReplayResult r = bo::run_replay(in, dir, job);
  ASSERT_TRUE(r.rezero.has_value());
  const auto fixed = mean_angles(dir / "a.csv");
  EXPECT_NEAR(fixed.first, 15.0, 0.02) << "before: " << plain.first;
  EXPECT_NEAR(fixed.second, -40.0, 0.02) << "before: " << plain.second;
  EXPECT_GT(std::abs(plain.first - 15.0) + std::abs(plain.second + 40.0), 0.5) << "the test needs an offset to remove";
  EXPECT_NEAR(r.rezero->beta2_change_rad / kDeg, 15.0 - plain.first, 0.02);
  fs::remove_all(dir);
}

TEST(RunReplay, GivenABadLineWhenReplayedThenTheErrorNamesFileAndLineAndNoOutputIsLeft) {
  const fs::path dir = temp_dir();
  const boomsense::testing::SyntheticCrane crane;
  auto rows = crane.rows(0.5, [](double) { return pose_at(15, -40); });
  boomsense::testing::write_recording(dir / "rec.tsv", rows);
  { std::ofstream(dir / "rec.tsv", std::ios::app) << "1\t2\t3\n"; }
  { std::ofstream(dir / "a.csv") << "old output\n"; }
  bo::ReplayJob job;
  job.recording = dir / "rec.tsv";
  job.angles_csv = dir / "a.csv";
  const std::string e = error_message([&] { bo::run_replay(synthetic_inputs(true), dir, job); }, "no error");
  EXPECT_NE(e.find("rec.tsv:" + std::to_string(rows.size() + 2) + ": "), std::string::npos) << e;
  EXPECT_EQ(slurp(dir / "a.csv"), "old output\n") << "a failed run leaves the old file as it was";
  fs::remove_all(dir);
}

TEST(RunReplay, GivenAnOutputThatIsAnInputThenRefusedBeforeAnythingIsWritten) {
  const fs::path dir = temp_dir();
  const boomsense::testing::SyntheticCrane crane;
  boomsense::testing::write_recording(dir / "rec.tsv", crane.rows(0.2, [](double) { return pose_at(15, -40); }));
  const std::string before = slurp(dir / "rec.tsv");
  bo::ReplayJob job;
  job.recording = dir / "rec.tsv";
  job.angles_csv = dir / "rec.tsv";
  job.inputs = {job.recording};
  EXPECT_THROW(bo::run_replay(synthetic_inputs(true), dir, job), std::runtime_error);
  EXPECT_EQ(slurp(dir / "rec.tsv"), before);
  // and angles without a pose calibration are refused, naming pose.json
  job.angles_csv = dir / "a.csv";
  const std::string e = error_message([&] { bo::run_replay(synthetic_inputs(false), dir, job); }, "no error");
  EXPECT_NE(e.find("pose.json: missing"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(FitPoseSamples, GivenSamplesOfKnownOffsetsWhenFittedThenTheBetasComeBackAndTheInSampleErrorIsZero) {
  // eq. 8 and 9: q2 = beta2 - gamma4 + gamma5, q3 = beta3 - gamma3 + gamma5 - q2
  const double beta2 = 0.3, beta3 = -0.2;
  std::vector<boomsense::pose::PoseSample> samples;
  for (int i = 0; i < 200; ++i) {
    boomsense::pose::PoseSample s;
    s.t_s = i * 0.01;
    s.q2_ref_rad = 0.2 + 0.002 * i;
    s.q3_ref_rad = -0.5 + 0.001 * i;
    s.gamma_rad[5] = 0.01;
    s.gamma_rad[4] = beta2 + s.gamma_rad[5] - s.q2_ref_rad;
    s.gamma_rad[3] = beta3 + s.gamma_rad[5] - s.q2_ref_rad - s.q3_ref_rad;
    s.valid = {false, false, false, true, true, true, false};
    s.still = i % 2 == 0;
    samples.push_back(s);
  }
  bo::PoseDriveParams params;
  const bo::PoseFitReport rep = bo::fit_pose_samples(samples, params);
  EXPECT_FALSE(rep.fell_back);
  EXPECT_EQ(rep.still_samples, 100u);
  EXPECT_NEAR(rep.calibration.beta2_rad, beta2, 1e-9);
  EXPECT_NEAR(rep.calibration.beta3_rad, beta3, 1e-9);
  EXPECT_LT(rep.q2_error_deg.max_abs, 1e-6);
  EXPECT_LT(rep.q3_error_deg.max_abs, 1e-6);
  // WHEN there is too little rest for the robust fit THEN the design document's means, flagged
  params.min_still_samples = 101;
  const bo::PoseFitReport fallback = bo::fit_pose_samples(samples, params);
  EXPECT_TRUE(fallback.fell_back);
  EXPECT_EQ(fallback.used, boomsense::pose::PoseFitMethod::kDesignDocument);
  EXPECT_NEAR(fallback.calibration.beta2_rad, beta2, 1e-9);
}

namespace {
// A drive whose q2 swings 20 deg (period 20 s) with rests; the units see
// q2 at t, the reference reports q2 at t - ref_delay_s, times ref_sign.
std::vector<boomsense::pose::PoseSample> swinging_drive(double ref_delay_s, double ref_sign) {
  const double beta2 = 0.3, beta3 = -0.2;
  const auto q2_at = [](double t) { return (10.0 + 20.0 * std::sin(2 * 3.14159265358979 * t / 20.0)) * kDeg; };
  std::vector<boomsense::pose::PoseSample> samples;
  for (int i = 0; i < 6000; ++i) {
    boomsense::pose::PoseSample s;
    s.t_s = i * 0.01;
    const double q2 = q2_at(s.t_s), q3 = -30 * kDeg;
    s.q2_ref_rad = ref_sign * q2_at(s.t_s - ref_delay_s);
    s.q3_ref_rad = q3;
    s.gamma_rad[5] = 0.01;
    s.gamma_rad[4] = beta2 + s.gamma_rad[5] - q2;
    s.gamma_rad[3] = beta3 + s.gamma_rad[5] - q2 - q3;
    s.valid = {false, false, false, true, true, true, false};
    s.still = i % 10 == 0;
    samples.push_back(s);
  }
  return samples;
}
}  // namespace

TEST(FitPoseSamples, GivenAReferenceOnALateClockThenTheShiftIsFoundAndReported) {
  const bo::PoseFitReport rep = bo::fit_pose_samples(swinging_drive(0.4, 1.0), bo::PoseDriveParams{});
  ASSERT_TRUE(rep.reference_shift_s.has_value());
  EXPECT_NEAR(*rep.reference_shift_s, 0.4, 0.021);
  EXPECT_LT(rep.q2_rmse_at_shift_deg, 0.05);
  // An honest reference reports no shift.
  EXPECT_FALSE(bo::fit_pose_samples(swinging_drive(0.0, 1.0), bo::PoseDriveParams{}).reference_shift_s);
}

TEST(FitPoseSamples, GivenAReferenceThatDisagreesWithTheDriveThenTheFitIsRefusedWithTheReason) {
  const auto refusal = [](double ref_delay_s, double ref_sign) {
    return error_message(
        [&] { (void)bo::fit_pose_samples(swinging_drive(ref_delay_s, ref_sign), bo::PoseDriveParams{}); }, "fitted");
  };
  const std::string flipped = refusal(0.0, -1.0);  // q2's sign flipped
  EXPECT_NE(flipped.find("disagree"), std::string::npos) << flipped;
  EXPECT_NE(flipped.find("nothing written"), std::string::npos) << flipped;
  // A clock 1.5 s off: refused, and the message names the shift.
  const std::string late = refusal(1.5, 1.0);
  EXPECT_NE(late.find("1.50 s later"), std::string::npos) << late;
}

TEST(ReadStrikesCsv, GivenABadSpanOrPositionThenTheErrorNamesFileLineAndColumn) {
  const fs::path dir = temp_dir();
  { std::ofstream(dir / "ref.csv") << "time_s,span,position\n1.0,2,0.5\n# note\n2.0,7,0.5\n"; }
  EXPECT_EQ(error_message([&] { bo::read_strikes_csv(dir / "ref.csv"); }),
            (dir / "ref.csv").string() + ":4: span '7' must be an integer 1..5");
  { std::ofstream(dir / "ref.csv") << "time_s,span,position\n1.0,2,1.5\n"; }
  EXPECT_THROW(bo::read_strikes_csv(dir / "ref.csv"), std::runtime_error);
  { std::ofstream(dir / "ref.csv") << "time_s,span,position\r\n3.0,2,0.5\r\n1.0,4,0.25\r\n"; }
  const auto s = bo::read_strikes_csv(dir / "ref.csv");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[0].t_s, 3.0) << "file order is kept";
  EXPECT_EQ(s[1].line, 3);
  EXPECT_EQ(s[1].span, 4);
  fs::remove_all(dir);
}

TEST(ReplayRecording, GivenPathLinesInTheRecordingThenEachUnitsClockSubtractsItsPathFromThere) {
  const fs::path dir = temp_dir();
  const boomsense::testing::SyntheticCrane crane;
  const auto rows = crane.rows(1.0, [](double) { return pose_at(15, -40); });
  // GIVEN the same recording twice, once with the client's `# path` lines at the top
  boomsense::testing::write_recording(dir / "plain.tsv", rows);
  {
    std::ofstream out(dir / "path.tsv");
    for (int unit = 1; unit <= 6; ++unit)
      out << boomsense::protocol::format_path_comment({crane.config.serial_by_unit.at(unit), 412}) << "\n";
    for (const auto& r : rows) out << boomsense::protocol::format_recording_row(r);
  }
  bp::Pipeline plain(crane.config, {}, std::nullopt, std::nullopt);
  bp::Pipeline with_path(crane.config, {}, std::nullopt, std::nullopt);
  EXPECT_EQ(bo::replay_recording(plain, dir / "plain.tsv", nullptr).path_delays, 0u);
  EXPECT_EQ(bo::replay_recording(with_path, dir / "path.tsv", nullptr).path_delays, 6u);
  // THEN every unit's samples are 412 us earlier on the cabin clock
  for (int unit = 1; unit <= 6; ++unit) {
    EXPECT_NEAR(plain.unit(unit).last_t_s - with_path.unit(unit).last_t_s, 412e-6, 0.5e-6)
        << unit;  // us in epoch doubles
    EXPECT_DOUBLE_EQ(with_path.unit(unit).path_delay_s, 412e-6);
  }
  fs::remove_all(dir);
}

TEST(CalibrationFiles, GivenAJsonSyntaxErrorThenTheTypedErrorNamesFileAndLine) {
  const fs::path dir = temp_dir();
  { std::ofstream(dir / "pose.json") << "{\n  \"version\": 1,\n  \"method\": robust\n}\n"; }
  try {
    cf::read_pose_calibration(dir / "pose.json");
    FAIL();
  } catch (const boomsense::protocol::ParseError& e) {
    EXPECT_EQ(e.line(), 3u) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind((dir / "pose.json").string() + ":3: not valid JSON", 0), 0u) << e.what();
  }
  { std::ofstream(dir / "pose.json") << "{\"version\": 1, \"method\": \"robust\"}\n"; }
  try {
    cf::read_pose_calibration(dir / "pose.json");
    FAIL();
  } catch (const boomsense::protocol::ParseError& e) {
    EXPECT_EQ(e.line(), 0u) << "a missing key has no line";
    EXPECT_NE(e.reason().find("beta2_deg"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}
