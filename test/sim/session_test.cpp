// Whole sessions written to real files: formats, determinism, parameters.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "boomsense/protocol/files.hpp"

#include "boomsense/crane/config.hpp"
#include "boomsense/protocol/recording.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/session.hpp"
#include "slurp.hpp"

namespace bs = boomsense::sim;
namespace fs = std::filesystem;

namespace {
using boomsense::testing::slurp;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("boomsense_sim_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

// A session of `kind` into a fresh directory `dir`.
bs::SessionOptions session_options(bs::ProgrammeKind kind, uint64_t seed, double duration_s, const std::string& dir) {
  bs::SessionOptions o;
  o.kind = kind;
  o.seed = seed;
  o.duration_s = duration_s;
  o.out_dir = fresh_dir(dir);
  return o;
}

boomsense::crane::CraneConfig crane() {
  return boomsense::crane::load_crane_config(fs::path(BOOMSENSE_SOURCE_DIR) / "config/crane.toml");
}
}  // namespace

TEST(SimParams, GivenCommittedSimTomlWhenLoadedThenEveryParameterIsStatedAndEqualsDefault) {
  const auto text = slurp(fs::path(BOOMSENSE_SOURCE_DIR) / "config/sim.toml");
  const auto loaded = bs::parse_sim_params(text, "sim.toml");
  for (const auto& p : bs::describe_params()) {
    const std::string line = p.key + " = " + p.default_text;
    EXPECT_NE(text.find("\n" + line + "\n"), std::string::npos) << "config/sim.toml lacks " << line;
    EXPECT_FALSE(p.reason.empty());
  }
  EXPECT_EQ(loaded.timing.sample_rate_hz, 1000.0);
}

TEST(SimParams, GivenTheDefaultsThenEachLiesWithinItsLimitsAndTheLimitsAreListed) {
  EXPECT_EQ(bs::limits_problem(bs::SimParams{}), "");
  bs::SimParams bad;
  bad.waves.components = 0;
  EXPECT_EQ(bs::limits_problem(bad), "waves.components must lie in [1, 64]");
  size_t limited = 0;
  for (const auto& p : bs::describe_params()) limited += !p.limits_text.empty();
  EXPECT_GE(limited, 40u);
}

TEST(SimParams, GivenBadTomlWhenParsedThenOneLineErrorNamesKeyAndLine) {
  auto err = [](const std::string& text) {
    try {
      bs::parse_sim_params(text, "sim.toml");
    } catch (const boomsense::protocol::ParseError& e) {
      // Typed: the file and line come apart from the reason.
      EXPECT_EQ(e.file(), "sim.toml");
      EXPECT_EQ(std::string(e.what()),
                "sim.toml" + (e.line() > 0 ? ":" + std::to_string(e.line()) : std::string()) + ": " + e.reason());
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err("version = 1\n[timing]\nsample_rate = 5\n"), "sim.toml:3: unknown key 'timing.sample_rate'");
  EXPECT_EQ(err("version = 1\n[waves]\nunit_gain = [1, 2]\n"),
            "sim.toml:3: waves.unit_gain must be an array of 6 numbers");
  EXPECT_EQ(err("version = 1\n[hydraulics]\nlift_frequency_hz = [3, 1]\n"),
            "sim.toml:3: hydraulics.lift_frequency_hz must be [min, max] with min <= max");
  EXPECT_EQ(err("version = 1\n[waves]\nloss_factor = 0.03\n"),
            "sim.toml:3: waves.loss_factor must be an array [min, max]");
  EXPECT_EQ(err("version = 1\n[can]\nrate_hz = \"fast\"\n"), "sim.toml:3: can.rate_hz must be a finite number");
  EXPECT_EQ(err("version = 1\n[can]\nrate_hz = 0\n"), "sim.toml:3: can.rate_hz must be > 0");
  // Typed counts and flags (issue 25): a count is a whole number within its
  // limits, a flag true or false (1 and 0 as older files wrote them).
  EXPECT_EQ(err("version = 1\n[waves]\ncomponents = 2.5\n"), "sim.toml:3: waves.components must be a whole number");
  EXPECT_EQ(err("version = 1\n[waves]\ncomponents = 65\n"), "sim.toml:3: waves.components must lie in [1, 64]");
  EXPECT_EQ(err("version = 1\n[engine]\nenabled = 2\n"), "sim.toml:3: engine.enabled must be true or false");
  EXPECT_EQ(err("version = 1\n[engine]\nenabled = \"yes\"\n"), "sim.toml:3: engine.enabled must be true or false");
  EXPECT_EQ(err("version = 1\n[session]\nhardware_seed = -1\n"), "sim.toml:3: session.hardware_seed must be >= 0");
  EXPECT_EQ(err("version = 1\n[hydraulics]\ndamping_ratio = [0.2, 1.0]\n"),
            "sim.toml:3: hydraulics.damping_ratio must lie in (0, 1)");
  EXPECT_EQ(err("version = 1\n[waves]\nband_hz = [20, 600]\n"),
            "sim.toml: waves.band_hz must stay below half of timing.sample_rate_hz");
  EXPECT_EQ(bs::parse_sim_params("version = 1\n[engine]\nenabled = 0\n[impacts]\nseries = 3.0\n", "s").engine.enabled,
            false);
  EXPECT_EQ(bs::parse_sim_params("version = 1\n[impacts]\nseries = 3.0\n", "s").impacts.series, 3);
  EXPECT_EQ(err("[can]\nrate_hz = 10\n"), "sim.toml: missing 'version = 1'");
  EXPECT_EQ(err("version = 3\n"), "sim.toml:1: version must be 1");
}

TEST(CanLog, GivenJointValuesWhenFormattedThenCandumpLineWithLittleEndianSignals) {
  EXPECT_EQ(bs::format_ecu_candump(1700000000123456LL, 0.0001, -0.0001, 1.0, 2.5),
            "(1700000000.123456) can0 0CFF1080#0100FFFF1027C409\n");
  EXPECT_EQ(bs::format_ecu_candump(5, 10.0, -10.0, 0, -1),  // saturates, never wraps
            "(0.000005) can0 0CFF1080#FF7F008000000000\n");
}

TEST(Session, GivenSameSeedWhenRunTwiceThenEveryFileIsByteIdentical) {
  const auto p = bs::SimParams{};
  bs::SessionOptions o = session_options(bs::ProgrammeKind::kMotion, 42, 4.0, "a");
  o.command_line = "test";
  const auto a = bs::run_session(p, crane(), o);
  o.out_dir = fresh_dir("b");
  const auto b = bs::run_session(p, crane(), o);
  ASSERT_EQ(a.files.size(), b.files.size());
  ASSERT_GE(a.files.size(), 7u);
  for (size_t i = 0; i < a.files.size(); ++i) {
    EXPECT_EQ(a.files[i].filename(), b.files[i].filename());
    EXPECT_EQ(slurp(a.files[i]), slurp(b.files[i])) << a.files[i];
  }
  o.seed = 43;
  o.out_dir = fresh_dir("c");
  const auto c = bs::run_session(p, crane(), o);
  EXPECT_NE(slurp(c.files[0]), slurp(a.files[0]));
  for (const auto& d : {"a", "b", "c"}) fs::remove_all(fresh_dir(d));
}

TEST(Session, GivenImpactsProgrammeWhenWrittenThenFilesParseAndReferenceFollowsTruth) {
  const auto p = bs::SimParams{};
  const bs::SessionOptions o = session_options(bs::ProgrammeKind::kImpacts, 7, 40.0, "impacts");
  const auto sum = bs::run_session(p, crane(), o);
  // The recording parses strictly with the project's own reader.
  boomsense::protocol::RecordingReader reader(o.out_dir / "recording.tsv");
  uint64_t n = 0;
  while (reader.next()) ++n;
  EXPECT_EQ(n, sum.frames);
  EXPECT_NEAR(static_cast<double>(n), 6 * 40000.0, 200.0);
  // Every reference row is near a truth event that a scanner sees: within a
  // scan period + jitter (valve and chassis knocks have no reference row).
  std::ifstream ref(o.out_dir / "impacts_reference.csv");
  std::ifstream truth(o.out_dir / "impacts_truth.csv");
  std::string line;
  std::getline(ref, line);
  EXPECT_EQ(line, "time_s,span,position");
  std::getline(truth, line);
  std::vector<double> truth_t;
  while (std::getline(truth, line)) {
    if (line.find(",valve-slam,") == std::string::npos && line.find(",chassis-knock,") == std::string::npos) {
      truth_t.push_back(std::stod(line.substr(0, line.find(','))));
    }
  }
  int rows = 0;
  while (std::getline(ref, line)) {
    const double tr = std::stod(line.substr(0, line.find(',')));
    double best = 1e9;
    for (double tt : truth_t) {
      if (std::abs(tr - tt) < std::abs(best)) best = tr - tt;
    }
    EXPECT_GE(best, -0.01);
    EXPECT_LE(best, 1.0 / 75.0 + 0.01);
    ++rows;
  }
  EXPECT_EQ(static_cast<size_t>(rows), truth_t.size());
  EXPECT_GE(rows, 5);
  // CAN log: every line is a candump -l line.
  std::ifstream can(o.out_dir / "can.log");
  int ecu = 0;
  while (std::getline(can, line)) {
    ASSERT_EQ(line.front(), '(');
    if (line.find(" can0 0CFF1080#") != std::string::npos) ++ecu;
  }
  // ~100 Hz, less a short adapter dropout if one fell into these 40 s.
  EXPECT_LE(ecu, 4002);
  EXPECT_GE(ecu, 3940);
  // Never overwrites: a second run into the same folder fails.
  EXPECT_THROW(bs::run_session(p, crane(), o), std::runtime_error);
  fs::remove_all(o.out_dir);
}

TEST(Session, GivenCalibrationWhenWrittenThenEightStillPosesSweepTemperature) {
  auto p = bs::SimParams{};
  const bs::SessionOptions o = session_options(bs::ProgrammeKind::kMotion, 3, 3.0 /* per pose */, "calib");
  bs::run_calibration(p, crane(), o);
  for (int k = 1; k <= 8; ++k) {
    const auto path = o.out_dir / ("calib_pose0" + std::to_string(k) + ".tsv");
    boomsense::protocol::RecordingReader reader(path);
    std::map<uint32_t, std::pair<double, double>> temp_range;
    uint64_t n = 0;
    while (auto row = reader.next()) {
      ++n;
      double g2 = 0;
      for (int16_t a : row->frame.accel_raw) g2 += std::pow(boomsense::protocol::accel_raw_to_mps2(a), 2);
      EXPECT_NEAR(std::sqrt(g2), 9.81, 2.5);  // gain, bias and noise, but still
      const double t = boomsense::protocol::temp_raw_to_degC(row->frame.temp_raw);
      auto [it, inserted] = temp_range.try_emplace(row->frame.serial, t, t);
      it->second.first = std::min(it->second.first, t);
      it->second.second = std::max(it->second.second, t);
    }
    EXPECT_NEAR(static_cast<double>(n), 18000.0, 30.0);
    ASSERT_EQ(temp_range.size(), 6u);
    for (const auto& [serial, r] : temp_range) {
      EXPECT_LT(r.first, -20.0);
      EXPECT_GT(r.second, 40.0);
    }
  }
  EXPECT_TRUE(fs::exists(o.out_dir / "units.json"));
  fs::remove_all(o.out_dir);
}
