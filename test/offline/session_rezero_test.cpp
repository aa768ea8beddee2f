// `replay --levels`: a session's level readings re-zero its joint angles
// (offline/session_rezero.hpp).
#include "boomsense/offline/session_rezero.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <tuple>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "error_message.hpp"
#include "test_dir.hpp"

namespace bo = boomsense::offline;
namespace cf = boomsense::calibration_files;
namespace fs = std::filesystem;
using Reference = boomsense::pose::PoseCalibration::LevelReference;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// 10 s of outputs at 100 Hz; the boom lifts at 2 deg/s over 4..6 s.
std::vector<bo::RezeroSample> session(double q2_deg, double q3_deg, double gamma5_rad) {
  std::vector<bo::RezeroSample> run;
  for (int i = 0; i < 1000; ++i) {
    bo::RezeroSample s;
    s.t_s = 100.0 + 0.01 * i;
    const bool lifting = s.t_s > 104.0 && s.t_s < 106.0;
    s.q2_rad = (q2_deg + (s.t_s > 104.0 ? 2.0 * (std::min(s.t_s, 106.0) - 104.0) : 0.0)) * kDeg;
    s.q3_rad = q3_deg * kDeg;
    s.q2_rate_radps = lifting ? 2.0 * kDeg : 0.0;
    s.gamma5_rad = gamma5_rad;
    s.gamma5_valid = true;
    run.push_back(s);
  }
  return run;
}

bo::LevelReading reading(double t_s, int segment, double deg, int line) {
  bo::LevelReading r;
  r.t_s = t_s;
  r.segment = segment;
  r.inclination_deg = deg;
  r.line = line;
  return r;
}

}  // namespace

TEST(RezeroFromLevels, GivenReadingsAtARestThenEachBetaChangesByTheReadingLessTheEstimate) {
  // GIVEN lift 10 deg and transfer -30 deg at rest; the level reads segment 2
  // 0.2 deg above q2 and segment 3 (q2 + q3 + 90) 0.1 deg below
  const auto run = session(10.0, -30.0, 0.02);
  const std::vector<bo::LevelReading> levels = {reading(102.0, 2, 10.2, 2), reading(102.0, 3, 69.9, 3)};
  const bo::SessionRezero column = bo::rezero_from_levels(run, levels, Reference{false, 0.0}, "l.csv");
  EXPECT_NEAR(column.beta2_change_rad / kDeg, 0.2, 1e-9);
  EXPECT_NEAR(column.beta3_change_rad / kDeg, -0.1, 1e-9);
  EXPECT_EQ(column.used[0], 1u);
  EXPECT_EQ(column.used[1], 1u);
  EXPECT_TRUE(column.dropped.empty());
  // AND against gravity the column's tilt (its gamma less unit 5's) comes off both
  const bo::SessionRezero gravity = bo::rezero_from_levels(run, levels, Reference{true, 0.03}, "l.csv");
  EXPECT_NEAR(gravity.beta2_change_rad, 0.2 * kDeg - 0.01, 1e-9);
  EXPECT_NEAR(gravity.beta3_change_rad, -0.1 * kDeg - 0.01, 1e-9);
}

TEST(RezeroFromLevels, GivenAReadingWhileTheBoomMovesThenItIsNamedAndDroppedAndASegmentLeftWithoutOneIsRefused) {
  const auto run = session(10.0, -30.0, 0.0);
  // GIVEN segment 2 read at a rest and while lifting, segment 3 only while lifting
  const std::vector<bo::LevelReading> levels = {reading(101.0, 2, 10.1, 2), reading(105.0, 2, 13.0, 3),
                                                reading(105.0, 3, 72.0, 4)};
  // THEN the reading at a rest alone would do for segment 2, but segment 3 has none: refused with why
  const std::string e = boomsense::testing::error_message([&] {
    bo::rezero_from_levels(run, levels, Reference{false, 0.0}, "shift.csv");
  });
  EXPECT_EQ(e,
            "shift.csv: no reading of segment 3 at a rest of this recording: cannot re-zero (read segments 2 and 3 "
            "at a rest)");
  // AND with segment 3 read at the later rest, the moving readings are named
  auto with_rest = levels;
  with_rest.push_back(reading(108.0, 3, 74.0, 5));  // q2 is 14 there: 14 - 30 + 90 = 74
  const bo::SessionRezero r = bo::rezero_from_levels(run, with_rest, Reference{false, 0.0}, "shift.csv");
  ASSERT_EQ(r.dropped.size(), 2u);
  EXPECT_EQ(r.dropped[0].rfind("shift.csv:3: segment 2 at ", 0), 0u) << r.dropped[0];
  EXPECT_NE(r.dropped[0].find("the boom was moving (lift/transfer 2.000 deg/s"), std::string::npos) << r.dropped[0];
  EXPECT_EQ(r.dropped[1].rfind("shift.csv:4: segment 3", 0), 0u) << r.dropped[1];
  EXPECT_NEAR(r.beta2_change_rad / kDeg, 0.1, 1e-9);
  EXPECT_NEAR(r.beta3_change_rad / kDeg, 0.0, 1e-9);
}

TEST(RezeroFromLevels, GivenThreeReadingsOfASegmentOneFarOffThenItIsDroppedAndTheOthersDecide) {
  const auto run = session(10.0, -30.0, 0.0);
  const std::vector<bo::LevelReading> levels = {reading(100.8, 2, 10.10, 2), reading(101.5, 2, 10.14, 3),
                                                reading(102.5, 2, 12.10, 4), reading(101.5, 3, 70.0, 5)};
  const bo::SessionRezero r = bo::rezero_from_levels(run, levels, Reference{false, 0.0}, "l.csv");
  ASSERT_EQ(r.dropped.size(), 1u);
  EXPECT_EQ(r.dropped[0], "l.csv:4: segment 2 disagrees with the others by 1.960 deg: dropped");
  EXPECT_EQ(r.used[0], 2u);
  EXPECT_NEAR(r.beta2_change_rad / kDeg, 0.12, 1e-9);  // the mean of the two left
}

TEST(RezeroFromLevels, GivenAReadingOutsideTheRecordingThenItIsDroppedWithTheReason) {
  const auto run = session(10.0, -30.0, 0.0);
  const std::vector<bo::LevelReading> levels = {reading(50.0, 2, 10.0, 2), reading(101.0, 2, 10.0, 3),
                                                reading(101.0, 3, 70.0, 4)};
  const bo::SessionRezero r = bo::rezero_from_levels(run, levels, Reference{false, 0.0}, "l.csv");
  ASSERT_EQ(r.dropped.size(), 1u);
  EXPECT_NE(r.dropped[0].find("l.csv:2: segment 2 at 50.000000 s: no estimate there"), std::string::npos)
      << r.dropped[0];
}

TEST(Rezeroed, GivenAChangeThenEveryBetaTheCalibrationHoldsMovesByIt) {
  boomsense::pose::PoseCalibration cal;
  cal.beta2_rad = 1.0, cal.beta3_rad = 2.0, cal.beta3_unit2_rad = 3.0;
  cal.model = boomsense::pose::PoseModel{};
  cal.model->beta2_rad = 1.0, cal.model->beta3_rad = 2.0, cal.model->beta3_unit2_rad = 3.0;
  bo::SessionRezero change;
  change.beta2_change_rad = 0.01, change.beta3_change_rad = -0.02;
  const auto r = bo::rezeroed(cal, change);
  EXPECT_DOUBLE_EQ(r.beta2_rad, 1.01);
  EXPECT_DOUBLE_EQ(r.beta3_rad, 1.98);
  EXPECT_DOUBLE_EQ(*r.beta3_unit2_rad, 2.98);
  EXPECT_DOUBLE_EQ(r.model->beta2_rad, 1.01);
  EXPECT_DOUBLE_EQ(r.model->beta3_rad, 1.98);
  EXPECT_DOUBLE_EQ(r.model->beta3_unit2_rad, 2.98);
}

TEST(PoseCalibrationFile, GivenALevelReferenceThenItIsWrittenAndReadBack) {
  const fs::path dir = boomsense::testing::fresh_test_dir("boomsense-rezero-test-");
  boomsense::pose::PoseCalibration cal;
  cal.level = Reference{true, 0.0123, {0.001, -0.002}};
  cf::write_pose_calibration(cal, dir / "pose.json", {});
  const auto back = cf::read_pose_calibration(dir / "pose.json");
  ASSERT_TRUE(back.level.has_value());
  EXPECT_TRUE(back.level->against_gravity);
  EXPECT_NEAR(back.level->column_gamma_rad, 0.0123, 1e-12);
  EXPECT_NEAR(back.level->offset_rad[0], 0.001, 1e-12);
  EXPECT_NEAR(back.level->offset_rad[1], -0.002, 1e-12);
  EXPECT_FALSE(cf::read_pose_calibration([&] {
                 cf::write_pose_calibration(boomsense::pose::PoseCalibration{}, dir / "ecu.json", {});
                 return dir / "ecu.json";
               }())
                   .level.has_value());
  fs::remove_all(dir);
}

namespace {
// Two rests on a chassis tilted so that unit 5's gravity angle in the boom's
// plane reads 0 at the first (lift 10 deg) and 0.02 rad at the second (lift 14 deg).
std::vector<bo::RezeroSample> tilted_session() {
  auto run = session(10.0, -30.0, 0.0);
  for (auto& s : run)
    if (s.t_s > 105.0) s.gamma5_rad = 0.02;
  return run;
}
// What a level reads on segment 2 and 3 at those rests: the estimate, the
// bend under the level (+0.1 and -0.2 deg) and, against gravity, the tilt
// 0.05 - gamma5 rad.
std::vector<bo::LevelReading> tilted_readings(bool against_gravity, double shift_deg) {
  std::vector<bo::LevelReading> r;
  int line = 2;
  for (const auto& [t, q2, gamma5] : {std::tuple{102.0, 10.0, 0.0}, std::tuple{108.0, 14.0, 0.02}}) {
    const double tilt = against_gravity ? (0.05 - gamma5) / kDeg : 0.0;
    r.push_back(reading(t, 2, q2 + 0.1 + tilt + shift_deg, line++));
    r.push_back(reading(t, 3, q2 - 30.0 + 90.0 - 0.2 + tilt + shift_deg, line++));
  }
  return r;
}
}  // namespace

TEST(LevelReferenceFromDrive, GivenReadingsBesideAnEcuCalibrationThenTheirHorizontalAndOffsetsAreKeptForLaterChecks) {
  const auto run = tilted_session();
  for (const bool gravity : {true, false}) {
    // GIVEN a level read against gravity (or the column) at two rests of the ECU's drive
    std::string why;
    std::vector<std::string> dropped;
    const Reference ref = bo::level_reference_from_drive(run, tilted_readings(gravity, 0.0), "cal.csv", why, dropped);
    EXPECT_TRUE(dropped.empty()) << dropped.front();
    // THEN the horizontal the readings spread least about is found, and said
    EXPECT_EQ(ref.against_gravity, gravity) << why;
    EXPECT_NE(why.find(gravity ? "against gravity (spread 0.000 deg" : "against the column"), std::string::npos) << why;
    // AND the same readings re-zero that drive by nothing
    const bo::SessionRezero same = bo::rezero_from_levels(run, tilted_readings(gravity, 0.0), ref, "cal.csv");
    EXPECT_NEAR(same.beta2_change_rad, 0.0, 1e-9);
    EXPECT_NEAR(same.beta3_change_rad, 0.0, 1e-9);
    // AND a later session whose readings sit 0.3 deg higher is re-zeroed by 0.3 deg, the bend taken off
    const bo::SessionRezero later = bo::rezero_from_levels(run, tilted_readings(gravity, 0.3), ref, "shift.csv");
    EXPECT_NEAR(later.beta2_change_rad / kDeg, 0.3, 1e-9);
    EXPECT_NEAR(later.beta3_change_rad / kDeg, 0.3, 1e-9);
  }
}
