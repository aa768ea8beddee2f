// The live path against the replay path (issue 25, item 4): the golden
// recording pushed through the client's live model (LiveEstimator: its
// pipeline parameters, its output contract) as the client would have seen
// it (rows in arrival order, each reference sample once the rows' receive
// time passed it, `# path` where it stands), compared with the reviewed
// A.csv / E.csv of `boomsense replay` (golden_replay_test.cpp) within the
// same tolerances. A drift between the two (another parameter, a unit
// conversion, an impact placed differently) fails here.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/daemon/clock.hpp"
#include "boomsense/live/live_estimator.hpp"
#include "boomsense/protocol/recording.hpp"

#include "golden_files.hpp"

namespace fs = std::filesystem;
namespace bl = boomsense::live;

namespace {

using golden::kDir;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

using golden::read_csv_numbers;

}  // namespace

namespace {
// `recording` through the live model against the replay's reviewed files.
void check_live_against_replay(const std::string& recording, const std::string& can_log, uint64_t expected_rows,
                               const std::string& angles_csv, const std::string& impacts_csv) {
  const auto reference = boomsense::can::load_reference_log(kDir / can_log);
  boomsense::daemon::ManualClock clock;
  bl::LiveEstimator live(boomsense::calibration_files::load_pipeline_inputs(golden::kCraneToml, kDir / "calib"), clock);
  live.keep_impact_records(100);
  std::map<int64_t, bl::PoseEstimate> by_time_us;  // every estimate, by its grid time
  bl::PoseEstimate latest;
  live.on_estimate = [&](const bl::PoseEstimate& e) {
    by_time_us[std::llround(e.t_s * 1e6)] = e;
    latest = e;
  };
  std::vector<bl::ImpactEstimate> got;
  std::vector<bl::PoseEstimate> pose_then;  // the latest estimate when each impact came out

  boomsense::protocol::RecordingReader reader(kDir / recording);
  reader.set_path_delay_sink([&](const boomsense::protocol::PathDelayComment& c) {
    live.set_path_delay(c.serial, static_cast<double>(c.min_delay_us) * 1e-6);
  });
  const auto& refs = reference.series.samples();
  size_t next_ref = 0;
  uint64_t rows = 0;
  while (auto row = reader.next()) {
    clock.set(row->recv_time_us + 50, row->recv_time_us);
    const double recv_s = static_cast<double>(row->recv_time_us) * 1e-6;
    while (next_ref < refs.size() && refs[next_ref].t_s <= recv_s) live.push_reference(refs[next_ref++]);
    live.push(0, *row);
    ++rows;
    for (const auto& i : live.take_impact_records()) {
      got.push_back(i);
      pose_then.push_back(latest);
    }
  }
  ASSERT_EQ(rows, expected_rows) << "the whole golden recording";

  // Angles: every reviewed row the live model reached (it has no end of
  // input: the replay's last grid points come from finish()).
  const auto expected = read_csv_numbers(kDir / angles_csv);
  ASSERT_GT(expected.size(), 300u);
  size_t compared = 0, bad = 0;
  for (const auto& e : expected) {
    const auto it = by_time_us.find(std::llround(e[0] * 1e6));
    if (it == by_time_us.end()) continue;
    ++compared;
    const double q2 = it->second.q.q2_rad / kDeg, q3 = it->second.q.q3_rad / kDeg;
    if ((std::abs(q2 - e[1]) > 0.002 || std::abs(q3 - e[2]) > 0.002) && bad++ < 5)
      ADD_FAILURE() << "t " << e[0] << ": live " << q2 << ", " << q3 << " replay " << e[1] << ", " << e[2];
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_GE(compared, expected.size() - 30) << "the live model missed grid times the replay has";
  EXPECT_EQ(by_time_us.size(), compared) << "the live model made grid times the replay has not";

  // Impacts: the same events, where the replay put them.
  const auto expected_impacts = read_csv_numbers(kDir / impacts_csv);
  ASSERT_EQ(got.size(), expected_impacts.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i].t_s, expected_impacts[i][0], 1.5e-6);
    EXPECT_EQ(got[i].primary_unit, static_cast<int>(expected_impacts[i][1]));
    EXPECT_EQ(got[i].span, static_cast<int>(expected_impacts[i][2]));
    EXPECT_NEAR(got[i].position, expected_impacts[i][3], 0.002);
    EXPECT_NEAR(got[i].magnitude_mps2, expected_impacts[i][4], 0.01);
    // The contract's point is on the boom the estimate then drew, at the
    // located arc length, with that estimate's slew.
    ASSERT_TRUE(pose_then[i].valid);
    const auto& k = live.pipeline().kinematics();
    const auto& q = pose_then[i].q;
    const Eigen::Vector3d on_boom = k.point_at_arc(k.span_arc_m(got[i].span, got[i].position, q), q);
    // (1 mm: the pipeline's pose then may carry a newer ECU extension than
    // the estimate's, 0.1 mm here.)
    EXPECT_LT((got[i].at_m - on_boom).norm(), 1e-3) << i;
    if (got[i].span == 1 && got[i].position < 1e-9) {
      EXPECT_LT((got[i].at_m - pose_then[i].centre_line_m.front()).norm(), 0.01) << "the tool: unit 1";
    }
    EXPECT_NEAR(got[i].slew_rad, q.q1_rad, 1e-9);
  }
}
}  // namespace

TEST(GoldenLive, GivenTheGoldenRecordingThroughTheLiveModelThenAnglesAndImpactsAreReplays) {
  check_live_against_replay("recording.tsv", "can.log", 23395, "expected_angles.csv", "expected_impacts.csv");
}

TEST(GoldenLive, GivenTheStrikeRecordingThroughTheLiveModelThenItsThreeImpactsAreReplays) {
  check_live_against_replay("strikes.tsv", "strikes_can.log", 41978, "expected_strikes_angles.csv",
                            "expected_strikes_impacts.csv");
}
