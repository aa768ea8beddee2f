// The CSV side of `boomsense attitude`: parsing errors name file and line; the
// golden output for the committed input.
#include "boomsense/offline/attitude_csv.hpp"
#include "error_message.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace boomsense::offline {

using attitude::DcmEkf;
using attitude::State;
using attitude::Variant;
using attitude::improved_params;
using attitude::paper_params;
namespace {

const std::string kData = BOOMSENSE_ATTITUDE_TEST_DATA;

std::string parse_error(const std::string& text) {
  std::istringstream in(text);
  return boomsense::testing::error_message([&] { read_imu_csv(in, "in.csv"); });
}

TEST(AttitudeCsv, ReadsColumnsByNameInAnyOrderWithSpacesAndCrlf) {
  std::istringstream in(
      "ax, t ,gx,gy,gz,ay,az,extra\r\n1.5,0.01,0.1,0.2,0.3,2.5,9.8,x\r\n\n1.5,0.02,0,0,0,2.5,9.8,y\n");
  const ImuCsv csv = read_imu_csv(in, "in.csv");
  ASSERT_EQ(csv.samples.size(), 2u);
  EXPECT_EQ(csv.t_text[0], "0.01");
  EXPECT_EQ(csv.samples[0].gyro_radps, Vector3(0.1, 0.2, 0.3));
  EXPECT_EQ(csv.samples[0].accel_mps2, Vector3(1.5, 2.5, 9.8));
}

TEST(AttitudeCsv, MissingHeaderColumnNamesColumnAndLine) {
  EXPECT_EQ(parse_error("t,gx,gy,ax,ay,az\n0,0,0,0,0,9.8\n"),
            "in.csv:1: header lacks column 'gz' (need t,gx,gy,gz,ax,ay,az)");
}

TEST(AttitudeCsv, HeaderlessFileIsAnError) {
  EXPECT_EQ(parse_error("0,0,0,0,0,0,9.8\n"), "in.csv:1: header lacks column 't' (need t,gx,gy,gz,ax,ay,az)");
  EXPECT_EQ(parse_error(""), "in.csv:0: empty file: no header t,gx,gy,gz,ax,ay,az");
}

TEST(AttitudeCsv, WrongFieldCountNamesLine) {
  EXPECT_EQ(parse_error("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.1,0,0,0,0,9.8\n"),
            "in.csv:3: expected 7 fields, found 6");
}

TEST(AttitudeCsv, NonNumericFieldNamesColumnAndLine) {
  EXPECT_EQ(parse_error("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.1,0,0,0,0,abc,9.8\n"),
            "in.csv:3: column 'ay': not a number 'abc'");
  EXPECT_EQ(parse_error("t,gx,gy,gz,ax,ay,az\n0,0,0,,0,0,9.8\n"), "in.csv:2: column 'gz': not a number ''");
  EXPECT_EQ(parse_error("t,gx,gy,gz,ax,ay,az\n0,0,0,1.5x,0,0,9.8\n"), "in.csv:2: column 'gz': not a number '1.5x'");
}

TEST(AttitudeCsv, NonIncreasingTimeNamesLine) {
  EXPECT_EQ(parse_error("t,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9.8\n1,0,0,0,0,0,9.8\n"),
            "in.csv:3: time 1 s does not increase");
  EXPECT_EQ(parse_error("t,gx,gy,gz,ax,ay,az\nnan,0,0,0,0,0,9.8\n"), "in.csv:2: column 't': time must be finite");
}

TEST(AttitudeCsv, NanSensorValueIsReadAndLeftToTheFilter) {
  std::istringstream in("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,nan,0,9.8\n");
  const ImuCsv csv = read_imu_csv(in, "in.csv");
  ASSERT_EQ(csv.samples.size(), 2u);
  EXPECT_TRUE(std::isnan(csv.samples[1].accel_mps2.x()));
}

TEST(AttitudeCsv, MissingFileIsAnError) {
  EXPECT_THROW(read_imu_csv_file(kData + "/does_not_exist.csv"), std::runtime_error);
}

std::vector<std::vector<double>> read_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) row.push_back(std::stod(field));
    rows.push_back(row);
  }
  return rows;
}

std::string run_golden(Variant variant) {
  const ImuCsv input = read_imu_csv_file(kData + "/golden_input.csv");
  DcmEkf filter(variant == Variant::kPaper ? paper_params() : improved_params());
  const std::string out_path = ::testing::TempDir() + "attitude_golden_" + std::string(to_string(variant)) + ".csv";
  std::FILE* out = std::fopen(out_path.c_str(), "w");
  EXPECT_NE(out, nullptr);
  const State end = write_up_csv(input, filter, out);
  std::fclose(out);
  EXPECT_EQ(end.rejected_non_finite, 1u);  // the NaN row
  EXPECT_EQ(end.restarts, 1u);             // the 1 s gap
  return out_path;
}

class Golden : public ::testing::TestWithParam<Variant> {};
INSTANTIATE_TEST_SUITE_P(Attitude, Golden, ::testing::Values(Variant::kPaper, Variant::kImproved),
                         [](const ::testing::TestParamInfo<Variant>& param_info) {
                           return std::string(to_string(param_info.param));
                         });

TEST_P(Golden, OutputMatchesCommittedGoldenFile) {
  // GIVEN the committed input; WHEN run; THEN the output is the reviewed one
  // to 1e-6 (the file has 7 decimals), times echoed as written
  const auto actual = read_rows(run_golden(GetParam()));
  const auto expected = read_rows(kData + "/golden_output_" + std::string(to_string(GetParam())) + ".csv");
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < actual.size(); ++i) {
    ASSERT_EQ(actual[i].size(), 4u);
    EXPECT_EQ(actual[i][0], expected[i][0]) << "row " << i;
    for (std::size_t c = 1; c < 4; ++c) ASSERT_NEAR(actual[i][c], expected[i][c], 1e-6) << "row " << i << " col " << c;
  }
}

TEST_P(Golden, GoldenOutputFollowsSimulatedTruth) {
  // The review of the golden file: it tracks the simulated up vector (the
  // worst case 0.3 deg here), apart from the first tenth of a second.
  const auto out = read_rows(kData + "/golden_output_" + std::string(to_string(GetParam())) + ".csv");
  const auto truth = read_rows(kData + "/golden_truth.csv");
  ASSERT_EQ(out.size(), truth.size());
  double max_deg = 0.0;
  for (std::size_t i = 10; i < out.size(); ++i) {
    const Vector3 u(out[i][1], out[i][2], out[i][3]);
    const Vector3 v(truth[i][1], truth[i][2], truth[i][3]);
    max_deg = std::max(max_deg, std::acos(std::min(1.0, u.normalized().dot(v.normalized()))) * 57.29577951308232);
  }
  EXPECT_LT(max_deg, 0.5);
}

}  // namespace
}  // namespace boomsense::offline
