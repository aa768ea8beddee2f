// What the golden tests share: where the committed recordings, calibration
// and reviewed outputs are, and reading their CSVs.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifndef BOOMSENSE_GOLDEN_DIR
#error "BOOMSENSE_GOLDEN_DIR must name test/golden"
#endif
#ifndef BOOMSENSE_CRANE_TOML
#error "BOOMSENSE_CRANE_TOML must name config/crane.toml"
#endif

namespace golden {

inline const std::filesystem::path kDir = BOOMSENSE_GOLDEN_DIR;
inline const std::filesystem::path kCraneToml = BOOMSENSE_CRANE_TOML;

// Each line's cells after the header line, which goes into `header`.
inline std::vector<std::vector<std::string>> read_csv_cells(const std::filesystem::path& p, std::string& header) {
  std::ifstream in(p);
  EXPECT_TRUE(in) << p;
  std::vector<std::vector<std::string>> rows;
  std::getline(in, header);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

// The same as numbers.
inline std::vector<std::vector<double>> read_csv_numbers(const std::filesystem::path& p) {
  std::string header;
  std::vector<std::vector<double>> rows;
  for (const auto& cells : read_csv_cells(p, header)) {
    std::vector<double> row;
    for (const auto& c : cells) row.push_back(std::stod(c));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace golden
