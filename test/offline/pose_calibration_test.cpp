// calib pose's drive parts (drive_parts.hpp), its LEVELS.csv reader
// (csv_files.hpp) and pose.json version 3 (calibration_files.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/offline/csv_files.hpp"
#include "boomsense/offline/drive_parts.hpp"
#include "boomsense/protocol/files.hpp"

namespace bo = boomsense::offline;
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("bs_posecal_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A reference that rests 5 s, lifts 20 deg in 4 s, rests 5 s, slews at
// 20 deg/s for 6 s, rests 5 s.
boomsense::crane::JointReferenceSeries drive() {
  std::vector<boomsense::crane::JointReference> v;
  for (int i = 0; i <= 2500; ++i) {
    const double t = 1000.0 + i * 0.01, x = t - 1000.0;
    boomsense::crane::JointReference r;
    r.t_s = t;
    r.q.q2_rad = (x < 5 ? 0 : x < 9 ? (x - 5) / 4 * 20 : 20) * kDeg;
    r.q.q1_rad = (x < 14 ? 0 : x < 20 ? (x - 14) * 20 : 120) * kDeg;
    v.push_back(r);
  }
  return boomsense::crane::JointReferenceSeries(std::move(v));
}

}  // namespace

TEST(DriveParts, GivenAReferenceThatRestsThreeTimesThenThreeSettledRestsAndOneSteadySlew) {
  const auto ref = drive();
  const auto rests = bo::reference_rests(ref, 1000.0, 1025.0);
  ASSERT_EQ(rests.size(), 3u);
  // Settled: 1.5 s after the lift stopped at 9 s, 0.5 s before the slew at 14 s.
  EXPECT_NEAR(rests[1].t0_s, 1010.5, 0.05);
  EXPECT_NEAR(rests[1].t1_s, 1013.5, 0.05);
  EXPECT_NEAR(rests[1].q.q2_rad / kDeg, 20.0, 1e-6);
  std::vector<double> t, rate;
  bo::reference_slew_rate(ref, 1000.0, 1025.0, t, rate);
  const auto slews = bo::steady_slews(t, rate);
  ASSERT_EQ(slews.size(), 1u);
  EXPECT_NEAR(slews[0].rate_radps / kDeg, 20.0, 0.01);
  EXPECT_GT(slews[0].t1_s - slews[0].t0_s, 5.5);
  const bo::DriveParts parts(rests, 1000.0, 1025.0, 3);
  EXPECT_EQ(parts.count(), 3u);
  EXPECT_EQ(parts.part_of(1000.0), 0);
  EXPECT_EQ(parts.part_of(1012.0), 1);
  EXPECT_EQ(parts.part_of(1024.0), 2);
  // Fewer rests than parts asked for: equal time blocks.
  const bo::DriveParts blocks(rests, 1000.0, 1025.0, 5);
  EXPECT_EQ(blocks.count(), 5u);
  EXPECT_EQ(blocks.part_of(1024.0), 4);
}

TEST(DriveParts, GivenTheUnitsRatesThenMotionRestsAreWhereTheyStayQuietOverTheSettleWindow) {
  std::vector<double> t, rate;
  for (int i = 0; i < 2000; ++i) {
    t.push_back(i * 0.01);
    const double x = i * 0.01;
    rate.push_back(x > 6 && x < 9 ? 0.2 : 0.001);  // moving from 6 to 9 s
  }
  const auto rests = bo::motion_rests(t, rate, 0.25 * kDeg);
  ASSERT_EQ(rests.size(), 2u);
  EXPECT_NEAR(rests[0].t1_s, 5.5, 0.02);   // 0.5 s before the motion
  EXPECT_NEAR(rests[1].t0_s, 10.5, 0.02);  // 1.5 s after it
}

TEST(LevelsCsv, GivenReadingsThenSortedByTimeAndEveryBadLineNamedWithItsLine) {
  const auto v = bo::parse_levels_csv("time_s,segment,inclination_deg\n10.5,3,-36.2\n# a note\n10.0,2,21.0\n", "L.csv");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].segment, 2);
  EXPECT_DOUBLE_EQ(v[0].inclination_deg, 21.0);
  EXPECT_EQ(v[0].line, 4);
  const auto error = [](const std::string& text) {
    try {
      (void)bo::parse_levels_csv(text, "L.csv");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error("time_s,segment,inclination_deg\n1,4,10\n").find("L.csv:2: segment"), std::string::npos);
  EXPECT_NE(error("time_s,segment,inclination_deg\n1,2,190\n").find("L.csv:2: inclination_deg must lie in (-180, 180]"),
            std::string::npos);
  EXPECT_NE(error("time_s,segment,inclination_deg\n1,2,-180\n").find("L.csv:2"), std::string::npos);
  EXPECT_NE(error("time_s,segment,inclination_deg\nnan,2,10\n").find("L.csv:2: time_s"), std::string::npos);
  EXPECT_NE(error("time_s,segment\n1,2\n").find("L.csv:1: header lacks column 'inclination_deg'"), std::string::npos);
  EXPECT_NE(error("time_s,segment,inclination_deg\n").find("no readings"), std::string::npos);
}

TEST(PoseJson, GivenAVersion3CalibrationThenItReadsBackWithItsModelAccelerometersAndEnvelope) {
  namespace bp = boomsense::pose;
  bp::PoseCalibration cal;
  cal.version = 3;
  cal.beta2_rad = -87.6 * kDeg;
  cal.beta3_rad = -177.2 * kDeg;
  bp::PoseModel m;
  m.terms.lever_arms = m.terms.bend_inner = true;
  m.beta2_rad = cal.beta2_rad;
  m.beta3_rad = cal.beta3_rad;
  m.offset_m[3] = {0.05, -0.02, 0.0};
  m.offset_m[5] = {0.0, 0.12, -0.07};
  m.bend_q2_rad = Eigen::Vector2d(0.1, 0.0) * kDeg;
  m.bend_f_min = {0.81, 0.375};
  m.bend_f_max = {0.99, 0.625};
  cal.model = m;
  bp::AccelCorrection a;
  a.K(0, 1) = 0.004;
  a.d_mps2 = {0.01, 0, -0.02};
  cal.accel[4] = a;
  cal.envelope.known = true;
  cal.envelope.q2_min_rad = 5 * kDeg;
  cal.envelope.q2_max_rad = 40 * kDeg;
  cal.envelope.q3_min_rad = -150 * kDeg;
  cal.envelope.q3_max_rad = -80 * kDeg;
  cal.envelope.slew_rate_max_radps = 25 * kDeg;
  cal.notes = {"7 rests"};
  const fs::path dir = temp_dir();
  boomsense::calibration_files::write_pose_calibration(cal, dir / "pose.json");
  const bp::PoseCalibration back = boomsense::calibration_files::read_pose_calibration(dir / "pose.json");
  ASSERT_TRUE(back.model);
  EXPECT_TRUE(back.model->terms.lever_arms && back.model->terms.bend_inner && !back.model->terms.unit2);
  EXPECT_NEAR(back.model->offset_m[3].x(), 0.05, 1e-12);
  EXPECT_NEAR(back.model->offset_m[5].y(), 0.12, 1e-12);
  EXPECT_NEAR(back.model->offset_m[5].z(), -0.07, 1e-12);  // across the boom
  EXPECT_EQ(back.model->offset_m[3].z(), 0.0);
  EXPECT_TRUE(back.model->offset_m[4].isZero());
  EXPECT_NEAR(back.model->bend_q2_rad.x() / kDeg, 0.1, 1e-9);
  EXPECT_EQ(back.model->bend_f_min[1], 0.375);
  EXPECT_EQ(back.model->bend_f_max[0], 0.99);
  ASSERT_TRUE(back.accel[4]);
  EXPECT_NEAR(back.accel[4]->K(0, 1), 0.004, 1e-12);
  EXPECT_NEAR(back.accel[4]->d_mps2.z(), -0.02, 1e-12);
  EXPECT_FALSE(back.accel[3]);
  EXPECT_TRUE(back.envelope.known);
  EXPECT_NEAR(back.envelope.q3_min_rad / kDeg, -150.0, 1e-9);
  EXPECT_NEAR(back.envelope.slew_rate_max_radps / kDeg, 25.0, 1e-9);
  ASSERT_EQ(back.notes.size(), 1u);
  // A model term this build does not know, and an implausible correction, are refused with the reason.
  std::string text = boomsense::protocol::read_text_file(dir / "pose.json");
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    std::ofstream(dir / "bad.json") << t;
    try {
      (void)boomsense::calibration_files::read_pose_calibration(dir / "bad.json");
    } catch (const boomsense::protocol::ParseError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(with("\"bend_inner\"", "\"bend_columns\"").find("unknown term"), std::string::npos);
  EXPECT_NE(with("0.004", "0.4").find("implausibly large"), std::string::npos);
  EXPECT_NE(with("0.375", "0.7").find("model.bend_f_range[1] must be a range within -1..1"), std::string::npos);
  // Unit 3's offset lies in its joint plane and is written as the two numbers
  // files have always held (read back above, 0 across the boom); unit 5's
  // has three. Four are refused.
  EXPECT_NE(with("-0.07", "-0.07, 0.5").find("units.5.position_offset_m must hold 2 or 3 numbers"), std::string::npos);
  // The writer refuses what the reader would: a gyro correction 25 % from a
  // rotation is not written, and the pose.json in place stays as it was.
  bp::PoseCalibration wrong = cal;
  bp::UnitGyroCalibration g;
  g.correction = 1.25 * Eigen::Matrix3d::Identity();
  wrong.gyro[2] = g;
  try {
    boomsense::calibration_files::write_pose_calibration(wrong, dir / "pose.json");
    ADD_FAILURE() << "a pose.json its reader refuses was written";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not near a rotation"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not written"), std::string::npos) << e.what();
  }
  EXPECT_EQ(boomsense::protocol::read_text_file(dir / "pose.json"), text);
  fs::remove_all(dir);
}
