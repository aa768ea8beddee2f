// The TSV recording (INTERFACES 2): the row parser, the `# path` comment and
// the file reader (protocol/recording.hpp) on arbitrary text.
// Properties:
//  * an accepted row has both times in the recording range and formats to
//    one LF-terminated line of 13 tab-separated columns that parses back to
//    the same row (the writer's rows are rows its readers accept);
//  * a rejected row is described in one line;
//  * an accepted `# path` comment formats back to itself;
//  * the reader in strict mode returns the rows the line parser accepts and
//    its error names a line that exists in the input; skipping, it counts
//    every rejected line and returns every accepted one; both read in
//    blocks of 1..64 bytes, so lines straddle reads.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/protocol/recording.hpp"
#include "fuzz_support.hpp"

namespace bp = boomsense::protocol;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static boomsense::fuzz::ScratchFile scratch("recording", ".tsv");
  const std::string_view text = boomsense::fuzz::as_text(data, size);

  // Line by line, as the reader splits (LF; a CR before it is the parser's).
  std::vector<bp::RecordingRow> accepted;
  uint64_t rejected = 0;
  uint64_t first_rejected_line = 0;
  boomsense::fuzz::for_each_line(text, [&](std::string_view line, uint64_t line_no) {
    bp::RecordingRow row;
    bp::RowErrorDetail detail;
    const bp::RowError error = bp::parse_recording_row(line, row, &detail);
    if (error == bp::RowError::kNoRow) {
      if (const auto comment = bp::parse_path_comment(line)) {
        const std::string again = bp::format_path_comment(*comment);
        FUZZ_CHECK(bp::parse_path_comment(again) == comment, "a path comment does not format back to itself");
      }
      return;
    }
    if (error != bp::RowError::kOk) {
      const std::string why = bp::describe(detail);
      FUZZ_CHECK(!why.empty() && why.find('\n') == std::string::npos, "a row error is not one line");
      if (rejected++ == 0) first_rejected_line = line_no;
      return;
    }
    FUZZ_CHECK(bp::recording_time_valid(row.send_time_us) && bp::recording_time_valid(row.recv_time_us),
               "accepted a time outside the recording range");
    FUZZ_CHECK(row.frame.serial <= bp::kSerialMask, "accepted a serial beyond 24 bits");
    const std::string formatted = bp::format_recording_row(row);
    FUZZ_CHECK(!formatted.empty() && formatted.back() == '\n' && formatted.find('\n') == formatted.size() - 1,
               "a formatted row is not one LF-terminated line");
    size_t tabs = 0;
    for (const char c : formatted) tabs += c == '\t' ? 1 : 0;
    FUZZ_CHECK(tabs == 12, "a formatted row has not 13 columns");
    bp::RecordingRow back;
    FUZZ_CHECK(bp::parse_recording_row(formatted, back) == bp::RowError::kOk, "a formatted row is rejected");
    FUZZ_CHECK(back == row, "a formatted row parses to another row: " + formatted);
    accepted.push_back(row);
  });

  const auto& path = scratch.write(text);
  // Blocks of 1..64 bytes (the default 1 MiB would hold any input whole):
  // lines straddle reads, and a line longer than a block grows it.
  const size_t block_bytes = 1 + (size > 0 ? data[0] % 64 : 0);
  const uint64_t lines = boomsense::fuzz::line_count(text);
  {
    bp::RecordingReader strict(path, bp::BadLinePolicy::kFail, block_bytes);
    size_t k = 0;
    try {
      while (const auto row = strict.next()) {
        FUZZ_CHECK(k < accepted.size() && *row == accepted[k], "the reader returned a row the parser did not");
        ++k;
      }
      FUZZ_CHECK(rejected == 0, "the strict reader passed over a bad line");
      FUZZ_CHECK(k == accepted.size(), "the strict reader lost rows");
    } catch (const bp::RecordingError& e) {
      FUZZ_CHECK(e.line() >= 1 && e.line() <= lines, std::string("error names a line not in the input: ") + e.what());
      FUZZ_CHECK(e.line() == first_rejected_line, std::string("error names another line: ") + e.what());
      FUZZ_CHECK(std::string(e.what()).find('\n') == std::string::npos, "the error is not one line");
    }
  }
  {
    bp::RecordingReader lenient(path, bp::BadLinePolicy::kSkipAndCount, block_bytes);
    size_t k = 0;
    while (const auto row = lenient.next()) {
      FUZZ_CHECK(k < accepted.size() && *row == accepted[k], "the lenient reader returned another row");
      ++k;
    }
    FUZZ_CHECK(k == accepted.size(), "the lenient reader lost rows");
    FUZZ_CHECK(lenient.bad_lines() == rejected, "the lenient reader miscounted bad lines");
    FUZZ_CHECK(lenient.line_number() <= lines, "the reader counted more lines than the input has");
  }
  return 0;
}
