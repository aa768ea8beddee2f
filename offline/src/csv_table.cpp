#include "boomsense/offline/csv_table.hpp"

#include "boomsense/protocol/files.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace boomsense::offline {
namespace {

std::string trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

CsvTable CsvTable::read(const std::filesystem::path& path, const std::vector<std::string>& required) {
  return parse(protocol::read_text_file(path), path.string(), required);
}

CsvTable CsvTable::parse(std::string_view text, const std::string& name, const std::vector<std::string>& required) {
  CsvTable t;
  t.name_ = name;
  int line_no = 0;
  bool have_header = false;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string line = trim(text.substr(pos, nl - pos));
    pos = nl + 1;
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields = split(line);
    if (!have_header) {
      t.header_ = std::move(fields);
      have_header = true;
      for (const auto& r : required)
        if (!t.has_column(r))
          throw protocol::ParseError(name, static_cast<uint64_t>(line_no), "header lacks column '" + r + "'");
      continue;
    }
    if (fields.size() != t.header_.size())
      throw protocol::ParseError(
          name, static_cast<uint64_t>(line_no),
          std::to_string(fields.size()) + " fields, header has " + std::to_string(t.header_.size()));
    t.cells_.push_back(std::move(fields));
    t.lines_.push_back(line_no);
  }
  if (!have_header) throw protocol::ParseError(name, 0, "empty (no header line)");
  return t;
}

bool CsvTable::has_column(std::string_view column) const {
  for (const auto& h : header_)
    if (h == column) return true;
  return false;
}

size_t CsvTable::column(std::string_view column) const {
  for (size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == column) return i;
  throw std::runtime_error(name_ + ": no column '" + std::string(column) + "'");
}

double CsvTable::number(size_t r, size_t c) const {
  const std::string& s = cells_[r][c];
  double v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v))
    throw protocol::ParseError(name_, static_cast<uint64_t>(lines_[r]), header_[c] + " '" + s + "' is not a number");
  return v;
}

int CsvTable::integer(size_t r, size_t c, int lo, int hi) const {
  const double v = number(r, c);
  if (v != std::floor(v) || v < lo || v > hi)
    throw protocol::ParseError(
        name_, static_cast<uint64_t>(lines_[r]),
        header_[c] + " '" + cells_[r][c] + "' must be an integer " + std::to_string(lo) + ".." + std::to_string(hi));
  return static_cast<int>(v);
}

}  // namespace boomsense::offline
