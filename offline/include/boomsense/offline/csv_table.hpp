// A comma-separated table with a header line, read by column name: what the
// report reads (A.csv, E.csv, REF.csv, impacts_truth.csv, labels.csv). Lines
// starting with '#' and empty lines are skipped; CR before LF is accepted.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace boomsense::offline {

class CsvTable {
 public:
  // Throws protocol::ParseError "PATH:LINE: what" when the file cannot be read,
  // has no header, lacks one of `required` columns, or a row has another
  // number of fields than the header.
  static CsvTable read(const std::filesystem::path& path, const std::vector<std::string>& required);
  static CsvTable parse(std::string_view text, const std::string& name, const std::vector<std::string>& required);

  size_t rows() const { return cells_.size(); }
  const std::string& name() const { return name_; }
  // 1-based file line of row r (for messages).
  int line(size_t r) const { return lines_[r]; }
  // Index of column `column`; throws naming the file if it is not there.
  size_t column(std::string_view column) const;
  bool has_column(std::string_view column) const;
  const std::string& text(size_t r, size_t c) const { return cells_[r][c]; }
  // The cell as a finite number; throws "PATH:LINE: COLUMN 'x' is not a number".
  double number(size_t r, size_t c) const;
  // The cell as an integer within [lo, hi]; throws naming file, line and column.
  int integer(size_t r, size_t c, int lo, int hi) const;

 private:
  std::string name_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> cells_;
  std::vector<int> lines_;
};

}  // namespace boomsense::offline
