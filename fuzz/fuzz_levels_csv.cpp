// calib pose's LEVELS.csv (INTERFACES section 5, offline::parse_levels_csv)
// and the CsvTable under it, on arbitrary text.
// Properties:
//  * an error is a one-line ParseError naming the file and a line that is in
//    the input (or none);
//  * accepted readings are not empty, sorted by time, every segment 2 or 3,
//    every time finite and every inclination in (-180, 180] deg;
//  * the readings written back as CSV (17 significant digits) parse to the
//    same readings.
#include <cmath>
#include <stdexcept>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "boomsense/offline/csv_files.hpp"
#include "boomsense/protocol/files.hpp"
#include "fuzz_support.hpp"

namespace bo = boomsense::offline;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = boomsense::fuzz::as_text(data, size);
  std::vector<bo::LevelReading> v;
  try {
    v = bo::parse_levels_csv(text, "levels.csv");
  } catch (const boomsense::protocol::ParseError& e) {
    boomsense::fuzz::check_parse_error(e, "levels.csv", text);
    return 0;
  } catch (const std::runtime_error& e) {  // a missing column
    boomsense::fuzz::check_one_line_error(e.what(), "levels.csv");
    return 0;
  }
  FUZZ_CHECK(!v.empty(), "no readings accepted");
  std::string written = "time_s,segment,inclination_deg\n";
  for (size_t i = 0; i < v.size(); ++i) {
    FUZZ_CHECK(std::isfinite(v[i].t_s), "a time that is not finite");
    FUZZ_CHECK(i == 0 || v[i - 1].t_s <= v[i].t_s, "readings out of time order");
    FUZZ_CHECK(v[i].segment == 2 || v[i].segment == 3, "a segment other than 2 or 3");
    FUZZ_CHECK(v[i].inclination_deg > -180.0 && v[i].inclination_deg <= 180.0, "an inclination outside (-180, 180]");
    char line[160];
    std::snprintf(line, sizeof line, "%.17g,%d,%.17g\n", v[i].t_s, v[i].segment,
                  v[i].inclination_deg);
    written += line;
  }
  std::vector<bo::LevelReading> back;
  try {
    back = bo::parse_levels_csv(written, "written");
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, std::string("the readings written back do not parse: ") + e.what());
  }
  FUZZ_CHECK(back.size() == v.size(), "another number of readings written back");
  for (size_t i = 0; i < v.size(); ++i)
    FUZZ_CHECK(back[i].t_s == v[i].t_s && back[i].segment == v[i].segment &&
                   back[i].inclination_deg == v[i].inclination_deg,
               "a reading written back parses to another");
  return 0;
}
