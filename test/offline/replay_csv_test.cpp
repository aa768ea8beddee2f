#include "boomsense/offline/replay_csv.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace bt = boomsense::offline;
namespace fs = std::filesystem;

namespace {
fs::path temp_path(const std::string& name) {
  return fs::temp_directory_path() / ("boomsense_csv_" + std::to_string(::getpid()) + "_" + name);
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(OutputCsv, TimeIsWrittenExactlyFromMicroseconds) {
  EXPECT_EQ(bt::format_time_s(1700000000123456LL), "1700000000.123456");
  EXPECT_EQ(bt::format_time_s(1700000000000001LL), "1700000000.000001");
  EXPECT_EQ(bt::format_time_s(0), "0.000000");
  EXPECT_EQ(bt::format_time_s(-1), "-0.000001");
}

TEST(OutputCsv, AnglesRowInDegreesAndNanForMissing) {
  EXPECT_EQ(bt::format_angles_row(1700000000500000LL, M_PI / 4, -M_PI / 2), "1700000000.500000,45.0000,-90.0000");
  EXPECT_EQ(bt::format_angles_row(1, -1e-9, NAN), "0.000001,0.0000,nan");
}

TEST(OutputCsv, ImpactRow) {
  EXPECT_EQ(bt::format_impact_row(1700000000000000LL, 3, 2, 0.25, 12.3456), "1700000000.000000,3,2,0.2500,12.346");
}

TEST(OutputCsv, GivenCommitThenFileHasHeaderAndRowsAndReplacesAnOldOutput) {
  const fs::path p = temp_path("A.csv");
  std::ofstream(p) << "old contents\n";
  {
    bt::CsvOutputFile out(p, bt::kAnglesCsvHeader);
    out.write_row(bt::format_angles_row(1000000, 0.0, 0.0));
    EXPECT_EQ(slurp(p), "old contents\n");  // untouched until commit
    out.commit();
    EXPECT_EQ(out.rows(), 1u);
  }
  EXPECT_EQ(slurp(p), "time_s,q2_deg,q3_deg\n1.000000,0.0000,0.0000\n");
  fs::remove(p);
}

TEST(OutputCsv, WithoutCommitNothingIsLeftBehind) {
  const fs::path p = temp_path("E.csv");
  {
    bt::CsvOutputFile out(p, bt::kImpactsCsvHeader);
    out.write_row("x");
  }
  EXPECT_FALSE(fs::exists(p));
  for (const auto& entry : fs::directory_iterator(p.parent_path()))
    EXPECT_EQ(entry.path().filename().string().rfind(p.filename().string() + ".tmp", 0), std::string::npos);
}

TEST(OutputCsv, RefusesToOverwriteAnInput) {
  const fs::path p = temp_path("REC.tsv");
  std::ofstream(p) << "input\n";
  try {
    bt::CsvOutputFile out(p, bt::kAnglesCsvHeader, {p});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ": is an input of this command; refusing to overwrite it");
  }
  EXPECT_EQ(slurp(p), "input\n");
  fs::remove(p);
  EXPECT_THROW(bt::CsvOutputFile("/nonexistent-dir/A.csv", bt::kAnglesCsvHeader), std::runtime_error);
}
