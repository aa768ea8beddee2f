// can-utils `candump -l` log lines (INTERFACES section 3):
//   (1700000000.123456) can0 0CFF1080#11223344AABBCCDD
// Also accepted, as can-utils writes them: 3-digit standard identifiers,
// remote frames `123#R` / `123#R5`, CAN FD `123##<flags><data>`, error frames
// (8 digits with bit 0x20000000), `.` between data bytes, the `_<dlc>` suffix
// of an 8-byte frame with a raw DLC of 9..15.
//
// The parser never throws on bad input and never reads out of bounds: it
// returns a typed error (fuzzed in test/can).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include "boomsense/can/frame.hpp"

namespace boomsense::can {

enum class CandumpError : uint8_t {
  kOk,
  kSkip,               // blank line or `#` comment: not an error, no frame
  kBadTimestamp,       // missing `(sec.frac)` or not a number
  kMissingInterface,   // no interface name after the timestamp
  kMissingSeparator,   // no `#` between identifier and data
  kBadIdentifier,      // not 3 or 8 hex digits, or beyond 29 bits
  kBadData,            // odd number of hex digits or a non-hex character
  kTooLong,            // more than 8 (classic) or 64 (FD) bytes, or not a valid FD length
  kBadRemote,          // `R` followed by something other than one DLC digit 0..8
  kBadDlcSuffix,       // `_x` suffix that is not a hex digit 9..F on an 8-byte frame
  kTrailingCharacters  // anything after the frame
};
const char* to_string(CandumpError error) noexcept;

struct CandumpRecord {
  CanFrame frame;
  std::string interface;
};

// Parses one line (a trailing CR/LF is allowed). `out` is written only on kOk.
CandumpError parse_candump_line(std::string_view line, CandumpRecord& out);

// The `candump -l` form of `frame` on `interface`, without a line end.
std::string format_candump_line(const CanFrame& frame, std::string_view interface);

enum class CandumpBadLine { kFail, kSkipAndCount };

// A candump log file read line by line. Errors name file and line.
class CandumpReader {
 public:
  // Throws protocol::ParseError ("PATH: cannot open CAN log: reason").
  explicit CandumpReader(const std::filesystem::path& path, CandumpBadLine policy = CandumpBadLine::kSkipAndCount);

  // Next frame or nullopt at end of file. kFail: a bad line throws
  // protocol::ParseError "PATH:LINE: reason"; kSkipAndCount: it is counted
  // (the line parser itself returns a typed CandumpError, never throws).
  std::optional<CandumpRecord> next();

  uint64_t line_number() const { return line_number_; }
  uint64_t frames() const { return frames_; }
  uint64_t bad_lines() const { return bad_lines_; }
  const std::string& first_bad_line() const { return first_bad_line_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  CandumpBadLine policy_;
  std::string line_;
  uint64_t line_number_ = 0;
  uint64_t frames_ = 0;
  uint64_t bad_lines_ = 0;
  std::string first_bad_line_;
};

}  // namespace boomsense::can
