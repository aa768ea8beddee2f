#include "boomsense/offline/csv_files.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "boomsense/offline/csv_table.hpp"
#include "boomsense/protocol/files.hpp"

namespace boomsense::offline {

std::vector<report::AngleSample> read_angles_csv(const std::filesystem::path& path) {
  const auto t = CsvTable::read(path, {"time_s", "q2_deg", "q3_deg"});
  const size_t ct = t.column("time_s"), c2 = t.column("q2_deg"), c3 = t.column("q3_deg");
  std::vector<report::AngleSample> v;
  v.reserve(t.rows());
  for (size_t r = 0; r < t.rows(); ++r) {
    v.push_back({t.number(r, ct), t.number(r, c2), t.number(r, c3)});
    if (r > 0 && v[r].t_s < v[r - 1].t_s)
      throw protocol::ParseError(path, static_cast<uint64_t>(t.line(r)), "time_s goes backwards");
  }
  if (v.empty()) throw protocol::ParseError(path, 0, "no rows");
  return v;
}

std::vector<report::ImpactEvent> read_impacts_csv(const std::filesystem::path& path) {
  const auto t = CsvTable::read(path, {"time_s", "primary_unit", "span", "position", "magnitude_ms2"});
  const size_t ct = t.column("time_s"), cu = t.column("primary_unit"), cs = t.column("span"), cp = t.column("position"),
               cm = t.column("magnitude_ms2");
  std::vector<report::ImpactEvent> v;
  for (size_t r = 0; r < t.rows(); ++r)
    v.push_back({t.number(r, ct), t.integer(r, cu, 1, 6), t.integer(r, cs, 1, 5), t.number(r, cp), t.number(r, cm)});
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  return v;
}

std::vector<report::ReferenceStrike> read_strikes_csv(const std::filesystem::path& path) {
  const auto t = CsvTable::read(path, {"time_s", "span", "position"});
  const size_t ct = t.column("time_s"), cs = t.column("span"), cp = t.column("position");
  std::vector<report::ReferenceStrike> v;
  for (size_t r = 0; r < t.rows(); ++r) {
    v.push_back({t.number(r, ct), t.integer(r, cs, 1, 5), t.number(r, cp), t.line(r)});
    if (v.back().position < 0 || v.back().position > 1)
      throw protocol::ParseError(path, static_cast<uint64_t>(t.line(r)), "position must be within 0..1");
  }
  return v;
}

namespace {

// The rows of a file of times and a word (impact kinds, motion labels), in
// the file's order.
template <typename Row>
std::vector<Row> timed_words(const std::filesystem::path& path, const std::string& word) {
  const auto t = CsvTable::read(path, {"time_s", word});
  const size_t ct = t.column("time_s"), cw = t.column(word);
  std::vector<Row> v;
  for (size_t r = 0; r < t.rows(); ++r) v.push_back({t.number(r, ct), t.text(r, cw)});
  return v;
}

}  // namespace

std::vector<report::TrueImpact> read_impact_truth_csv(const std::filesystem::path& path) {
  return timed_words<report::TrueImpact>(path, "kind");
}

namespace {

std::vector<LevelReading> levels_from(const CsvTable& t) {
  const size_t ct = t.column("time_s"), cs = t.column("segment"), ci = t.column("inclination_deg");
  std::vector<LevelReading> v;
  for (size_t r = 0; r < t.rows(); ++r) {
    LevelReading l;
    l.t_s = t.number(r, ct);
    l.segment = t.integer(r, cs, 2, 3);
    const double deg = t.number(r, ci);
    if (!(deg > -180.0 && deg <= 180.0))
      throw protocol::ParseError(t.name(), static_cast<uint64_t>(t.line(r)),
                                 "inclination_deg must lie in (-180, 180]");
    l.inclination_deg = deg;
    l.line = t.line(r);
    v.push_back(l);
  }
  if (v.empty()) throw protocol::ParseError(t.name(), 0, "no readings");
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  return v;
}

}  // namespace

std::vector<LevelReading> read_levels_csv(const std::filesystem::path& path) {
  return levels_from(CsvTable::read(path, {"time_s", "segment", "inclination_deg"}));
}

std::vector<LevelReading> parse_levels_csv(std::string_view text, const std::string& name) {
  return levels_from(CsvTable::parse(text, name, {"time_s", "segment", "inclination_deg"}));
}

std::vector<report::Label> read_labels_csv(const std::filesystem::path& path) {
  return timed_words<report::Label>(path, "motion");
}

}  // namespace boomsense::offline
