// Golden replay (STYLE habit 6): a small committed recording of the
// simulator's crane (3.9 s, six units at 1 kHz: an abrupt slew, a hard
// strike on the tool, the slew back; made by make_recording.sh with the
// calibration files in calib/) through `boomsense replay`'s library path
// (offline::run_replay), compared with the reviewed A.csv and E.csv with a
// tolerance. A change of the estimator shows up here as a failing diff;
// regenerate with
//   BOOMSENSE_REGENERATE_GOLDEN=1 build/<preset>/test/golden/test_golden_replay
// and review the diff of test/golden/expected_angles.csv and expected_impacts.csv.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/offline/replay.hpp"

#include "golden_files.hpp"

namespace fs = std::filesystem;
namespace bo = boomsense::offline;

namespace {

using golden::kDir;

using golden::read_csv_cells;

// Column tolerances: times to the microsecond (1 us for an interpolated
// event time), integers exactly, angles 0.002 deg, position 0.002, magnitude
// 0.01 m/s^2 (rounding may differ across compilers and libms).
void compare(const fs::path& got, const fs::path& expected, const std::vector<double>& tolerance) {
  std::string hg, he;
  const auto g = read_csv_cells(got, hg);
  const auto e = read_csv_cells(expected, he);
  EXPECT_EQ(hg, he);
  ASSERT_EQ(g.size(), e.size()) << got << " vs " << expected;
  size_t bad = 0;
  for (size_t r = 0; r < g.size(); ++r) {
    ASSERT_EQ(g[r].size(), e[r].size()) << "row " << r + 2;
    for (size_t c = 0; c < g[r].size(); ++c) {
      const double d = std::abs(std::stod(g[r][c]) - std::stod(e[r][c]));
      if (d > tolerance[c] && bad++ < 5)
        ADD_FAILURE() << expected.filename() << " row " << r + 2 << " column " << c + 1 << ": " << g[r][c]
                      << " expected " << e[r][c];
    }
  }
  EXPECT_EQ(bad, 0u);
}

// `recording` and its CAN log through offline::run_replay into a fresh
// folder: A.csv and E.csv there.
struct GoldenRun {
  fs::path out;
  bo::ReplayResult result;
};
GoldenRun replay_golden(const std::string& recording, const std::string& can_log) {
  GoldenRun g;
  g.out = fs::temp_directory_path() / ("bs_golden_" + recording + "_" + std::to_string(::getpid()));
  fs::create_directories(g.out);
  const auto inputs = boomsense::calibration_files::load_pipeline_inputs(golden::kCraneToml, kDir / "calib");
  const auto reference = boomsense::can::load_reference_log(kDir / can_log);
  bo::ReplayJob job;
  job.recording = kDir / recording;
  job.angles_csv = g.out / "A.csv";
  job.impacts_csv = g.out / "E.csv";
  job.reference = &reference.series;
  job.inputs = {job.recording};
  job.params = bo::offline_pipeline_params(bo::AttitudeVariant::kCrane, true);
  g.result = bo::run_replay(inputs, kDir / "calib", job);
  return g;
}

// Compares with the reviewed files, or (BOOMSENSE_REGENERATE_GOLDEN) writes them.
void compare_or_regenerate(const GoldenRun& g, const std::string& angles, const std::string& impacts) {
  if (std::getenv("BOOMSENSE_REGENERATE_GOLDEN") != nullptr) {
    fs::copy_file(g.out / "A.csv", kDir / angles, fs::copy_options::overwrite_existing);
    fs::copy_file(g.out / "E.csv", kDir / impacts, fs::copy_options::overwrite_existing);
    fs::remove_all(g.out);
    GTEST_SKIP() << "regenerated " << kDir / angles << " and " << impacts << ": review the diff";
  }
  compare(g.out / "A.csv", kDir / angles, {0.5e-6, 0.002, 0.002});
  compare(g.out / "E.csv", kDir / impacts, {1.5e-6, 0, 0, 0.002, 0.01});
  fs::remove_all(g.out);
}

}  // namespace

TEST(GoldenReplay, GivenTheCommittedRecordingWhenReplayedThenAnglesAndImpactsMatchTheReviewedFiles) {
  const GoldenRun g = replay_golden("recording.tsv", "can.log");
  const bo::ReplayResult& r = g.result;

  // The reviewed outputs are themselves right: the strike found on the tool
  // (span 1, position 0, 1700000199.766667 s in the simulator's truth; checked
  // in expected_impacts.csv) and the angles within 0.5 deg of the ECU's after
  // the first 0.5 s (the filters start cold in the middle of a drive, and
  // their 1 s accelerometer low-pass has not settled in 3.9 s: 0.41 deg at
  // worst here).
  EXPECT_EQ(r.run.rows, 23395u);
  EXPECT_EQ(r.impact_rows, 1u);
  ASSERT_GT(r.q2_error_deg.size(), 300u);
  for (size_t i = 50; i < r.q2_error_deg.size(); ++i) {
    ASSERT_LT(std::abs(r.q2_error_deg[i]), 0.5) << i;
    ASSERT_LT(std::abs(r.q3_error_deg[i]), 0.5) << i;
  }
  compare_or_regenerate(g, "expected_angles.csv", "expected_impacts.csv");
}

// Several impacts (issue 25, item 4): strikes.tsv, three strikes on two spans
// while the boom rests (make_strikes.sh).
TEST(GoldenReplay, GivenTheStrikeRecordingWhenReplayedThenEveryStrikeIsOnItsSpanAndTheFilesMatch) {
  const GoldenRun g = replay_golden("strikes.tsv", "strikes_can.log");
  const bo::ReplayResult& r = g.result;
  EXPECT_EQ(r.run.rows, 41978u);
  // Right in themselves: each of the truth's three strikes found once, on its
  // span, within 15 ms of its time (the truth: make_strikes.sh). The
  // positions are the committed calibration's locator's, errors and all
  // (0.88 for 0.85; 0.10 and 0.27 for 0.27 and 0.41 on span 3): the file
  // locks them as a regression, it does not claim them.
  ASSERT_EQ(r.impact_rows, 3u);
  std::string header;
  const auto rows = read_csv_cells(g.out / "E.csv", header);
  ASSERT_EQ(rows.size(), 3u);
  const double truth_s[] = {1700000045.786503, 1700000048.199504, 1700000050.363310};
  const int truth_span[] = {2, 3, 3};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::stod(rows[i][0]), truth_s[i], 0.015) << i;
    EXPECT_EQ(std::stoi(rows[i][2]), truth_span[i]) << i;
  }
  compare_or_regenerate(g, "expected_strikes_angles.csv", "expected_strikes_impacts.csv");
}
