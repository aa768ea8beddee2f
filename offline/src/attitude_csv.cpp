#include "boomsense/offline/attitude_csv.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string_view>

namespace boomsense::offline {

namespace {

constexpr std::array<std::string_view, 7> kColumns = {"t", "gx", "gy", "gz", "ax", "ay", "az"};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Splits on commas into fields (trimmed); fields view into line.
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

[[noreturn]] void fail(const std::string& name, std::size_t line, const std::string& what) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

ImuCsv read_imu_csv(std::istream& in, const std::string& name) {
  ImuCsv csv;
  std::string line;
  std::size_t line_no = 0;
  std::array<std::size_t, 7> index{};
  std::size_t n_fields = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view view = trim(line);
    if (view.empty()) continue;
    const std::vector<std::string_view> fields = split(view);
    if (!have_header) {
      for (std::size_t c = 0; c < kColumns.size(); ++c) {
        std::size_t found = fields.size();
        for (std::size_t f = 0; f < fields.size(); ++f) {
          if (fields[f] == kColumns[c]) found = f;
        }
        if (found == fields.size()) {
          fail(name, line_no, "header lacks column '" + std::string(kColumns[c]) + "' (need t,gx,gy,gz,ax,ay,az)");
        }
        index[c] = found;
      }
      n_fields = fields.size();
      have_header = true;
      continue;
    }
    if (fields.size() != n_fields) {
      fail(name, line_no, "expected " + std::to_string(n_fields) + " fields, found " + std::to_string(fields.size()));
    }
    std::array<double, 7> v{};
    for (std::size_t c = 0; c < kColumns.size(); ++c) {
      const std::string_view field = fields[index[c]];
      const char* first = field.data();
      const char* last = field.data() + field.size();
      const auto [ptr, ec] = std::from_chars(first, last, v[c]);
      if (field.empty() || ec != std::errc{} || ptr != last) {
        fail(name, line_no, "column '" + std::string(kColumns[c]) + "': not a number '" + std::string(field) + "'");
      }
    }
    if (!std::isfinite(v[0])) fail(name, line_no, "column 't': time must be finite");
    if (!csv.samples.empty() && !(v[0] > csv.samples.back().t_s)) {
      fail(name, line_no, "time " + std::string(fields[index[0]]) + " s does not increase");
    }
    ImuSample s;
    s.t_s = v[0];
    s.gyro_radps = Vector3(v[1], v[2], v[3]);
    s.accel_mps2 = Vector3(v[4], v[5], v[6]);
    csv.samples.push_back(s);
    csv.t_text.emplace_back(fields[index[0]]);
  }
  if (in.bad()) fail(name, line_no, "read error");
  if (!have_header) fail(name, line_no, "empty file: no header t,gx,gy,gz,ax,ay,az");
  return csv;
}

ImuCsv read_imu_csv_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open for reading");
  return read_imu_csv(in, path);
}

State write_up_csv(const ImuCsv& input, DcmEkf& filter, std::FILE* out) {
  std::fputs("t,ux,uy,uz\n", out);
  char buf[160];
  for (std::size_t i = 0; i < input.samples.size(); ++i) {
    const ImuSample& s = input.samples[i];
    const attitude::Output o = filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
    const int n = std::snprintf(buf, sizeof buf, ",%.7f,%.7f,%.7f\n", o.up.x(), o.up.y(), o.up.z());
    std::fputs(input.t_text[i].c_str(), out);
    std::fwrite(buf, 1, static_cast<std::size_t>(n), out);
  }
  return filter.state();
}

}  // namespace boomsense::offline
