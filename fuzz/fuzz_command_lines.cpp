// The server's command channel line handling (server/command_channel.hpp,
// CommandLineBuffer) and the escaping of each line for the log, on
// arbitrary bytes arriving in arbitrary pieces.
// Properties:
//  * the lines delivered are exactly the LF-terminated lines of the input,
//    in order, each without its LF and one CR before it, whatever the piece
//    sizes, up to the first line longer than kMaxLineBytes;
//  * every delivered line is at most kMaxLineBytes; a longer line is
//    reported as over-long (never delivered, never silently held);
//  * after each piece, what is held is one incomplete line (no LF) of at
//    most kMaxLineBytes + 2 bytes;
//  * a line's log rendering is printable ASCII, one line.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "boomsense/daemon/log.hpp"
#include "boomsense/server/command_channel.hpp"
#include "fuzz_support.hpp"

namespace bsv = boomsense::server;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  uint32_t seed = data[0] * 2246822519u + 7u;
  const std::string_view bytes = boomsense::fuzz::as_text(data + 1, size - 1);

  // Expected: the LF-terminated lines, up to the first over-long one.
  std::vector<std::string> expected;
  bool expect_overlong = false;
  for (size_t start = 0;;) {
    const size_t nl = bytes.find('\n', start);
    std::string_view line = bytes.substr(start, nl == std::string_view::npos ? std::string_view::npos : nl - start);
    if (nl == std::string_view::npos) {
      // A partial last line beyond the limit (plus room for its CR LF) is over-long too.
      expect_overlong = line.size() > bsv::kMaxLineBytes + 2;
      break;
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.size() > bsv::kMaxLineBytes) {
      expect_overlong = true;
      break;
    }
    expected.emplace_back(line);
    start = nl + 1;
  }

  bsv::CommandLineBuffer buffer;
  std::vector<std::string> got;
  bool overlong = false;
  for (size_t pos = 0; pos < bytes.size() && !overlong;) {
    seed = seed * 1664525u + 1013904223u;
    const size_t piece = std::min<size_t>(bytes.size() - pos, 1 + (seed >> 20) % 4096);
    const auto result = buffer.append(bytes.substr(pos, piece), [&](std::string_view line) {
      FUZZ_CHECK(line.size() <= bsv::kMaxLineBytes, "a delivered line is over-long");
      FUZZ_CHECK(line.find('\n') == std::string_view::npos, "a delivered line holds an LF");
      const std::string logged = boomsense::daemon::escape_for_log(line);
      for (const char c : logged)
        FUZZ_CHECK(c >= 0x20 && c < 0x7F, "the log rendering of a line holds a control or non-ASCII byte");
      got.emplace_back(line);
    });
    pos += piece;
    overlong = result == bsv::CommandLineBuffer::Result::kOverlong;
    if (!overlong)
      FUZZ_CHECK(buffer.pending_bytes() <= bsv::kMaxLineBytes + 2, "more than one line's bytes held");
  }
  FUZZ_CHECK(overlong == expect_overlong, overlong ? "over-long reported for no over-long line"
                                                   : "an over-long line was not reported");
  FUZZ_CHECK(got.size() <= expected.size(), "more lines delivered than the input has");
  for (size_t i = 0; i < got.size(); ++i) FUZZ_CHECK(got[i] == expected[i], "line " + std::to_string(i) + " differs");
  if (!overlong) FUZZ_CHECK(got.size() == expected.size(), "a complete line was not delivered");
  return 0;
}
