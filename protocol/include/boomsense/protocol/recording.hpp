// The 13-column TSV recording of ../shared/INTERFACES.md section 2:
//   ax ay az gx gy gz temp serial send_s send_us recv_s recv_us usec
// Host only (uses the standard library and exceptions).
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "boomsense/protocol/files.hpp"
#include "boomsense/protocol/frame.hpp"

namespace boomsense::protocol {

struct RecordingRow {
  ImuFrame frame;
  int64_t send_time_us = 0;  // server UTC, microseconds since the epoch
  int64_t recv_time_us = 0;  // client UTC, microseconds since the epoch

  friend bool operator==(const RecordingRow&, const RecordingRow&) = default;
};

// "FILE:LINE: what" — thrown for a bad line (strict mode) or an unreadable file.
class RecordingError : public ParseError {
 public:
  using ParseError::ParseError;
};

// The times a recording can hold (INTERFACES 2: `send_*` and `recv_*` are
// UTC seconds and microseconds; its readers take non-negative integers):
// 0 (the epoch) to kMaxRecordingTime_us, whose seconds times 1e6 still fit
// an int64. The writer (the client) and every reader use this one range: a
// frame stamped outside it is never written (the client counts it `bad`),
// so a recording the project writes is one its tools read.
inline constexpr int64_t kMaxRecordingTime_s = INT64_MAX / 1'000'000 - 1;
inline constexpr int64_t kMaxRecordingTime_us = kMaxRecordingTime_s * 1'000'000 + 999'999;
constexpr bool recording_time_valid(int64_t t_us) { return t_us >= 0 && t_us <= kMaxRecordingTime_us; }

// Formats one row, aligned for 8-column tabs (every field is right-aligned
// in a width below 8 or exactly 8, so columns line up), LF-terminated, no
// trailing blanks. Both times must be recording_time_valid().
std::string format_recording_row(const RecordingRow& row);

// Why a line is not a row. Typed: the parser never throws.
enum class RowError : uint8_t {
  kOk,
  kNoRow,              // blank or `#` comment line: not an error, no row
  kColumnCount,        // not 13 tab-separated columns
  kNotInt16,           // ax..gz outside int16 or not an integer
  kBadTemperature,     // temp not a 16-bit integer
  kBadSerial,          // serial not a 24-bit decimal
  kBadTime,            // send_s, send_us, recv_s, recv_us not a non-negative integer
  kMicrosecondsRange,  // send_us or recv_us above 999999
  kBadCounter,         // usec not a uint32
};

// Where in the line: the column (0-based, -1 for the line) and its text.
struct RowErrorDetail {
  RowError error = RowError::kOk;
  int column = -1;
  int columns_found = 0;
  std::string_view field;
};
// "column ax is not an int16: 'x'", "expected 13 tab-separated columns, found 3", ...
std::string describe(const RowErrorDetail& detail);

// Parses one line (a trailing CR/LF is allowed) into `out`, which is written
// only on kOk. A temperature written as unsigned 16-bit by old clients
// (32768..65535) is folded back into int16 range. Cannot throw.
RowError parse_recording_row(std::string_view line, RecordingRow& out, RowErrorDetail* detail = nullptr) noexcept;

// The comment `# path SERIAL min_delay_us N` (INTERFACES section 2): the
// smallest one-way delay, in microseconds, from that unit's frame to its
// recv_* stamp, as the client measured it. Readers use it where present and
// work without it.
struct PathDelayComment {
  uint32_t serial = 0;
  int64_t min_delay_us = 0;
  friend bool operator==(const PathDelayComment&, const PathDelayComment&) = default;
};

// "# path 1193046 min_delay_us 412", without line end.
std::string format_path_comment(const PathDelayComment& comment);
// The comment if `line` is one (blanks or tabs between the words, N an
// integer, a 24-bit serial); nullopt for any other line. Cannot fail.
std::optional<PathDelayComment> parse_path_comment(std::string_view line) noexcept;

enum class BadLinePolicy { kFail, kSkipAndCount };

// A recording read in large blocks (no per-line stream calls: replay reads
// millions of rows), lines split in place.
class RecordingReader {
 public:
  // Throws RecordingError if the file cannot be opened. `block_bytes`: the
  // size of each read (grown for a longer line); the fuzz target reads in
  // small blocks so that lines straddle them.
  static constexpr size_t kDefaultBlockBytes = 1 << 20;
  explicit RecordingReader(const std::filesystem::path& path, BadLinePolicy policy = BadLinePolicy::kFail,
                           size_t block_bytes = kDefaultBlockBytes);
  ~RecordingReader();
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  // Next data row, or nullopt at end of file. In kFail mode a bad line throws
  // RecordingError naming file and line; in kSkipAndCount mode it is skipped
  // and counted in bad_lines(), and the first one is kept in first_bad_line().
  // A `# path` comment on the way is handed to the path-delay sink first.
  std::optional<RecordingRow> next();

  // Called for every `# path` comment, in file order, before the row after it.
  void set_path_delay_sink(std::function<void(const PathDelayComment&)> sink) { path_sink_ = std::move(sink); }

  uint64_t line_number() const { return line_number_; }
  // Bytes of the file consumed so far (for progress).
  uint64_t bytes_read() const { return bytes_consumed_; }
  uint64_t bad_lines() const { return bad_lines_; }
  const std::string& first_bad_line() const { return first_bad_line_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  // The next line (without its LF) or false at the end of the file.
  bool next_line(std::string_view& line);

  std::filesystem::path path_;
  int fd_ = -1;
  BadLinePolicy policy_;
  std::string buffer_;
  size_t begin_ = 0, end_ = 0;  // unread bytes: buffer_[begin_, end_)
  bool eof_ = false;
  uint64_t bytes_consumed_ = 0;
  uint64_t line_number_ = 0;
  uint64_t bad_lines_ = 0;
  std::string first_bad_line_;
  std::function<void(const PathDelayComment&)> path_sink_;
};

// Creates `base` + ".tsv" new, or `base-1.tsv`, `base-2.tsv`, ... if taken
// (O_EXCL: an existing file is never opened for writing). Returns the path
// created. Throws std::runtime_error if the directory is missing or not
// writable.
std::filesystem::path create_new_file(const std::string& base, const std::string& extension, int& fd_out);

// NAME_<local time YYYYmmdd-HHMMSS> (section 5).
std::string timestamped_name(const std::string& name, std::time_t now);

}  // namespace boomsense::protocol
