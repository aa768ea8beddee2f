#include "boomsense/offline/replay_csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace boomsense::offline {
namespace {
constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

void append_fixed(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out += "nan";
    return;
  }
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  // "-0.0000" reads as a sign where there is none.
  std::string s(buf, n > 0 ? static_cast<size_t>(n) : 0);
  if (s.find_first_not_of("-0.") == std::string::npos && s.front() == '-') s.erase(0, 1);
  out += s;
}
}  // namespace

std::string format_time_s(int64_t t_us) {
  const bool negative = t_us < 0;
  const uint64_t magnitude = negative ? static_cast<uint64_t>(-(t_us + 1)) + 1 : static_cast<uint64_t>(t_us);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%s%llu.%06llu", negative ? "-" : "",
                static_cast<unsigned long long>(magnitude / 1000000),
                static_cast<unsigned long long>(magnitude % 1000000));
  return buf;
}

int64_t nearest_us(double t_s) { return static_cast<int64_t>(std::llroundl(static_cast<long double>(t_s) * 1e6L)); }

std::string format_angles_row(int64_t t_us, double q2_rad, double q3_rad) {
  std::string row = format_time_s(t_us);
  row += ',';
  append_fixed(row, q2_rad * kDegPerRad, 4);
  row += ',';
  append_fixed(row, q3_rad * kDegPerRad, 4);
  return row;
}

std::string format_angles_quality_row(int64_t t_us, double q2_rad, double q3_rad, bool q2_extrapolated,
                                      bool q3_extrapolated) {
  const auto word = [](bool extrapolated) { return extrapolated ? "extrapolated" : "ok"; };
  return format_angles_row(t_us, q2_rad, q3_rad) + ',' + word(q2_extrapolated) + ',' + word(q3_extrapolated);
}

std::string format_impact_row(int64_t t_us, int primary_unit, int span, double position, double magnitude_ms2) {
  std::string row = format_time_s(t_us);
  row += ',' + std::to_string(primary_unit) + ',' + std::to_string(span) + ',';
  append_fixed(row, position, 4);
  row += ',';
  append_fixed(row, magnitude_ms2, 3);
  return row;
}

CsvOutputFile::CsvOutputFile(const std::filesystem::path& path, std::string_view header,
                             const std::vector<std::filesystem::path>& inputs)
    : file_(path, inputs) {
  write_row(header);
  rows_ = 0;
}

void CsvOutputFile::write_row(std::string_view row) {
  file_.write(row);
  file_.write("\n");
  ++rows_;
}

void CsvOutputFile::commit() { file_.commit(); }

}  // namespace boomsense::offline
