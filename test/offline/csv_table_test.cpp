#include "boomsense/offline/csv_table.hpp"
#include "error_message.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

using boomsense::offline::CsvTable;

namespace {

std::string error_of(const std::string& text, const std::vector<std::string>& required, int row_check = -1) {
  return boomsense::testing::error_message([&] {
    const auto t = CsvTable::parse(text, "E.csv", required);
    if (row_check >= 0) (void)t.number(static_cast<size_t>(row_check), 0);
  });
}

}  // namespace

TEST(CsvTable, GivenCommentsSpacesAndCrlfThenColumnsReadByName) {
  const auto t = CsvTable::parse("# made by hand\r\nspan, time_s\r\n2, 1.5\r\n\r\n3,2.5\n", "x.csv", {"time_s"});
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.number(1, t.column("time_s")), 2.5);
  EXPECT_EQ(t.integer(0, t.column("span"), 1, 5), 2);
  EXPECT_EQ(t.line(1), 5);
}

TEST(CsvTable, GivenMissingColumnThenErrorNamesFileLineAndColumn) {
  EXPECT_EQ(error_of("time_s,position\n1,0.5\n", {"time_s", "span"}), "E.csv:1: header lacks column 'span'");
}

TEST(CsvTable, GivenShortRowThenErrorNamesItsLine) {
  EXPECT_EQ(error_of("a,b\n1,2\n3\n", {}), "E.csv:3: 1 fields, header has 2");
}

TEST(CsvTable, GivenTextWhereANumberBelongsThenErrorNamesLineAndColumn) {
  EXPECT_EQ(error_of("time_s\n# c\n1x\n", {}, 0), "E.csv:3: time_s '1x' is not a number");
  EXPECT_NE(error_of("time_s\nnan\n", {}, 0), "");
}

TEST(CsvTable, GivenIntegerOutOfRangeThenThrows) {
  const auto t = CsvTable::parse("span\n6\n1.5\n", "R.csv", {});
  EXPECT_THROW((void)t.integer(0, 0, 1, 5), std::runtime_error);
  EXPECT_THROW((void)t.integer(1, 0, 1, 5), std::runtime_error);
}

TEST(CsvTable, GivenEmptyTextThenThrows) {
  EXPECT_EQ(error_of("# only a comment\n", {}), "E.csv: empty (no header line)");
}
