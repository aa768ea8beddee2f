// Process level: the real `boomsense calib imu` on real recording files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration_files/imu_calibration_file.hpp"
#include "synthetic_session.hpp"

namespace cal = boomsense::calibration;
namespace cf = boomsense::calibration_files;
namespace synth = boomsense::calibration::synth;
namespace fs = std::filesystem;

namespace {
struct Run {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Run run_tool(const std::string& args, const fs::path& dir) {
  const auto out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string(BOOMSENSE_TOOL) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  Run r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

class CalibImuCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("boomsense_calib_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    synth::SessionSpec spec;
    spec.rate_hz = 50.0;
    spec.duration_s = 600.0;
    spec.start_degC = 0.0;
    spec.end_degC = 30.0;
    units_ = {synth::make_truth(1193046, 1), synth::make_truth(1193047, 1)};
    const auto dirs = synth::standard_poses(8);
    for (size_t p = 0; p < dirs.size(); ++p) {
      const auto path = dir_ / ("pose" + std::to_string(p) + ".tsv");
      synth::write_recording(path, synth::generate_pose(spec, units_, dirs[p], p));
      files_ += " " + path.string();
      first_files_.push_back(path);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::vector<synth::UnitTruth> units_;
  std::string files_;
  std::vector<fs::path> first_files_;
};
}  // namespace

TEST_F(CalibImuCli, GivenEightPoseRecordings_WhenCalibrated_ThenOneFilePerSerialWithinTargets) {
  const auto before = slurp(first_files_[0]);
  const auto out_dir = dir_ / "calib" / "nested";  // created if missing
  const auto r = run_tool("calib imu --calib " + out_dir.string() + " --smooth-window 501" + files_, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(first_files_[0]), before);  // input untouched
  for (const auto& truth : units_) {
    const auto path = cf::calibration_file_name(out_dir, truth.serial);
    ASSERT_TRUE(fs::exists(path)) << path;
    const auto c = cf::read_calibration(path);
    EXPECT_EQ(c.pose_files.size(), 8u);
    EXPECT_EQ(c.scores.size(), 4u);
    for (double t = c.min_degC; t <= c.max_degC; t += 0.5) {
      const auto k = c.at(t);
      const auto b = truth.bias_mps2(t);
      for (size_t a = 0; a < 3; ++a) EXPECT_NEAR(k.accel_bias_mps2[a], b[a], 0.03) << t;
    }
    EXPECT_NE(r.out.find(std::to_string(truth.serial)), std::string::npos);
  }
  // The replay side: the whole directory loads by serial.
  const auto set = cf::load_calibration_directory(out_dir);
  EXPECT_EQ(set.size(), 2u);
}

TEST_F(CalibImuCli, GivenFivePoses_WhenCalibrated_ThenNonZeroExitAndOneLineErrorsNamingUnitAndFile) {
  std::string five;
  for (size_t p = 0; p < 5; ++p) five += " " + first_files_[p].string();
  const auto r = run_tool("calib imu --calib " + (dir_ / "c5").string() + " --smooth-window 501" + five, dir_);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("serial 1193046: only 5 distinct still poses"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pose0.tsv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(cf::calibration_file_name(dir_ / "c5", 1193046)));
}

TEST_F(CalibImuCli, GivenMalformedRecording_ThenErrorNamesFileAndLine) {
  const auto bad = dir_ / "bad.tsv";
  std::ofstream(bad) << "# header\n1 2 3 not a row\n";
  const auto r = run_tool("calib imu --calib " + (dir_ / "cb").string() + " " + bad.string() + files_, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.tsv:2"), std::string::npos) << r.err;
}
