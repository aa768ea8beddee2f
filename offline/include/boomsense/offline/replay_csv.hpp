// The time-stamped CSV outputs of `boomsense replay` (INTERFACES section 5):
//   A.csv  time_s,q2_deg,q3_deg
//          (with `replay --angle-quality`: ...,q2_quality,q3_quality)
//   E.csv  time_s,primary_unit,span,position,magnitude_ms2
// Times are UTC epoch seconds on the receiving client's clock, written exactly
// from integer microseconds (no floating-point rounding of the epoch).
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "boomsense/protocol/files.hpp"

namespace boomsense::offline {

inline constexpr std::string_view kAnglesCsvHeader = "time_s,q2_deg,q3_deg";
// A.csv with each joint's quality word after the angles: "ok", or
// "extrapolated" outside the calibrated envelope (pose::check_envelope), the
// words MQTT's quality flags use. The first three columns are the contract's.
inline constexpr std::string_view kAnglesQualityCsvHeader = "time_s,q2_deg,q3_deg,q2_quality,q3_quality";
inline constexpr std::string_view kImpactsCsvHeader = "time_s,primary_unit,span,position,magnitude_ms2";

// "1700000000.123456"; negative times as "-0.000001".
std::string format_time_s(int64_t t_us);

// The microsecond nearest to t_s, rounded correctly (the product t_s * 1e6
// is formed in extended precision: in a double, epoch seconds times 1e6
// carry only a quarter microsecond and can round the wrong way).
int64_t nearest_us(double t_s);

// One A.csv row without line end; angles in degrees with 4 decimals, "nan" if not finite.
std::string format_angles_row(int64_t t_us, double q2_rad, double q3_rad);
// The same with the quality words of kAnglesQualityCsvHeader.
std::string format_angles_quality_row(int64_t t_us, double q2_rad, double q3_rad, bool q2_extrapolated,
                                      bool q3_extrapolated);

// One E.csv row without line end; position 0..1 with 4 decimals, magnitude with 3.
std::string format_impact_row(int64_t t_us, int primary_unit, int span, double position, double magnitude_ms2);

// A CSV output: a header line, then rows, through protocol::OutputFile (a
// temporary renamed over `path` by commit(), so a failed run never leaves a
// truncated file; a path that is one of the command's inputs is refused;
// every write error fatal). Errors: std::runtime_error "PATH: reason".
class CsvOutputFile {
 public:
  CsvOutputFile(const std::filesystem::path& path, std::string_view header,
                const std::vector<std::filesystem::path>& inputs = {});
  // Destroyed without commit(): the temporary is removed.
  CsvOutputFile(const CsvOutputFile&) = delete;
  CsvOutputFile& operator=(const CsvOutputFile&) = delete;

  void write_row(std::string_view row);  // adds the LF
  void commit();
  uint64_t rows() const { return rows_; }

 private:
  protocol::OutputFile file_;
  uint64_t rows_ = 0;
};

}  // namespace boomsense::offline
