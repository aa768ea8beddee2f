#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration_files/imu_calibration_file.hpp"

namespace cal = boomsense::calibration;
namespace cf = boomsense::calibration_files;
namespace fs = std::filesystem;

namespace {
cal::ImuCalibration two_knot_calibration(uint32_t serial) {
  cal::ImuCalibration c;
  c.serial = serial;
  c.method = "joint";
  c.min_degC = 0.0;
  c.max_degC = 20.0;
  cal::CalibrationKnot k0, k1;
  k0.temp_degC = 0.0;
  k0.accel_bias_mps2 = {0.1, -0.2, 0.3};
  k0.accel_gain = {1.01, 0.99, 1.0};
  k0.gyro_bias_radps = {0.01, 0.0, -0.01};
  k1.temp_degC = 20.0;
  k1.accel_bias_mps2 = {0.3, -0.2, 0.1};
  k1.accel_gain = {1.03, 0.99, 1.02};
  k1.gyro_bias_radps = {0.03, 0.0, -0.03};
  c.knots = {k0, k1};
  return c;
}

fs::path temp_dir(const char* name) {
  const fs::path d =
      fs::temp_directory_path() / (std::string("boomsense_cal_") + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(Apply, GivenKnotTemperature_WhenApplied_ThenEquation2Exactly) {
  const auto c = two_knot_calibration(1);
  const cal::Vec3 s = {1.0, 2.0, 9.0};
  const auto a = c.accel_mps2(s, 0.0);
  EXPECT_NEAR(a[0], (1.0 - 0.1) / 1.01, 1e-12);
  EXPECT_NEAR(a[1], (2.0 + 0.2) / 0.99, 1e-12);
  EXPECT_NEAR(a[2], (9.0 - 0.3) / 1.0, 1e-12);
  const auto w = c.gyro_radps({0.5, 0.5, 0.5}, 20.0);
  EXPECT_NEAR(w[0], 0.47, 1e-12);
  EXPECT_NEAR(w[2], 0.53, 1e-12);
}

TEST(Apply, GivenTemperatureBetweenKnots_WhenApplied_ThenBiasAndGainInterpolatedLinearly) {
  const auto c = two_knot_calibration(1);
  const auto k = c.at(5.0);
  EXPECT_NEAR(k.accel_bias_mps2[0], 0.15, 1e-12);
  EXPECT_NEAR(k.accel_gain[2], 1.005, 1e-12);
  const auto a = c.accel_mps2({1.0, 0.0, 0.0}, 5.0);
  EXPECT_NEAR(a[0], (1.0 - 0.15) / 1.015, 1e-12);
}

TEST(Apply, GivenCrossAxisTerms_WhenApplied_ThenUpperTriangularMix) {
  auto c = two_knot_calibration(1);
  c.accel_cross = {0.01, 0.02, 0.03};
  const auto u = two_knot_calibration(1).accel_mps2({1.0, 2.0, 9.0}, 0.0);
  const auto a = c.accel_mps2({1.0, 2.0, 9.0}, 0.0);
  EXPECT_NEAR(a[0], u[0] + 0.01 * u[1] + 0.02 * u[2], 1e-12);
  EXPECT_NEAR(a[1], u[1] + 0.03 * u[2], 1e-12);
  EXPECT_NEAR(a[2], u[2], 1e-12);
}

TEST(Apply, GivenNaNTemperature_ThenNaNOutput) {
  const auto a = two_knot_calibration(1).accel_mps2({1, 2, 3}, std::nan(""));
  EXPECT_TRUE(std::isnan(a[0]));
}

TEST(CalibrationSet, GivenTemperaturesOutsideRange_WhenAppliedManyTimes_ThenWarnsOnceAndHoldsEndValue) {
  cal::CalibrationSet set;
  set.add(two_knot_calibration(42));
  std::vector<std::string> warnings;
  set = cal::CalibrationSet();
  // load_directory is the path with a sink; here via a directory.
  const auto dir = temp_dir("range");
  cf::write_calibration(two_knot_calibration(42), cf::calibration_file_name(dir, 42));
  set = cf::load_calibration_directory(dir, nullptr, [&](const std::string& m) { warnings.push_back(m); });
  boomsense::protocol::RecordingRow row;
  row.frame.serial = 42;
  row.frame.accel_raw[0] = 4096;
  for (int i = 0; i < 1000; ++i) set.apply(row, 30.0 + 0.01 * i);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("42"), std::string::npos);
  EXPECT_NE(warnings[0].find("outside"), std::string::npos);
  const auto hot = set.apply(row, 35.0);
  const auto edge = set.apply(row, 20.0);
  EXPECT_TRUE(hot.calibrated);
  EXPECT_DOUBLE_EQ(hot.accel_mps2[0], edge.accel_mps2[0]);
  EXPECT_NEAR(edge.accel_mps2[0], (9.81 - 0.3) / 1.03, 1e-12);
  fs::remove_all(dir);
}

TEST(CalibrationSet, GivenUnknownSerial_WhenApplied_ThenScaledValuesAndOneWarning) {
  std::vector<std::string> warnings;
  const auto dir = temp_dir("unknown");
  auto set = cf::load_calibration_directory(dir, nullptr, [&](const std::string& m) { warnings.push_back(m); });
  boomsense::protocol::RecordingRow row;
  row.frame.serial = 9;
  row.frame.accel_raw[2] = 4096;
  for (int i = 0; i < 10; ++i) {
    const auto s = set.apply(row, 20.0);
    EXPECT_FALSE(s.calibrated);
    EXPECT_NEAR(s.accel_mps2[2], 9.81, 1e-12);
  }
  EXPECT_EQ(warnings.size(), 1u);
  fs::remove_all(dir);
}

TEST(CalibrationFile, GivenWrittenCalibration_WhenRead_ThenIdentical) {
  const auto dir = temp_dir("roundtrip");
  auto c = two_knot_calibration(1193046);
  c.accel_cross = {1e-3, -2e-3, 3.3e-4};
  c.pose_files = {"a.tsv", "b.tsv"};
  c.pose_rms_mps2 = {0.01, 0.02};
  c.scores.push_back({"joint", 0.0123, 0.001, 8});
  const auto path = cf::calibration_file_name(dir, c.serial);
  EXPECT_EQ(path.filename(), "imu-1193046.json");
  cf::write_calibration(c, path);
  const auto r = cf::read_calibration(path);
  EXPECT_EQ(r.serial, c.serial);
  EXPECT_EQ(r.version, cal::kCalibrationFileVersion);
  EXPECT_EQ(r.method, "joint");
  EXPECT_EQ(r.min_degC, 0.0);
  EXPECT_EQ(r.max_degC, 20.0);
  ASSERT_EQ(r.knots.size(), 2u);
  EXPECT_EQ(r.knots[1].accel_gain, c.knots[1].accel_gain);  // bit-exact round trip
  EXPECT_EQ(r.knots[0].accel_bias_mps2, c.knots[0].accel_bias_mps2);
  EXPECT_EQ(r.accel_cross, c.accel_cross);
  EXPECT_EQ(r.pose_files, c.pose_files);
  fs::remove_all(dir);
}

TEST(CalibrationFile, GivenBadFiles_WhenRead_ThenErrorNamesThePath) {
  const auto dir = temp_dir("bad");
  const auto p = dir / "imu-5.json";
  { std::ofstream(p) << "{\"format\": \"boomsense-imu-calibration\", \"version\": 99}"; }
  try {
    cf::read_calibration(p);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("version"), std::string::npos) << e.what();
  }
  { std::ofstream(p) << "{ not json"; }
  EXPECT_THROW(cf::read_calibration(p), std::runtime_error);
  EXPECT_THROW(cf::load_calibration_directory(dir), std::runtime_error);
  EXPECT_THROW(cf::load_calibration_directory(dir / "missing"), std::runtime_error);
  fs::remove_all(dir);
}
