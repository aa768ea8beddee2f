// `candump -l` logs (can/candump.hpp) through the ECU reference decoder with
// a transport-protocol layout (can/reference.hpp), and the file reader.
// Properties:
//  * an accepted line formats back to a line that parses to the same frame
//    and interface; a formatted line is one line;
//  * accepted frames keep their limits (identifier bits, length 0..8 or a
//    CAN FD length, at most 64);
//  * every reference sample decoded is finite where its signal is present;
//  * the reader in strict mode names, on error, the first line the line
//    parser rejects (a line that exists); skipping, it counts them all.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "boomsense/can/candump.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/can/transport.hpp"
#include "boomsense/protocol/files.hpp"
#include "fuzz_support.hpp"

namespace bc = boomsense::can;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static boomsense::fuzz::ScratchFile scratch("candump", ".log");
  const std::string_view text = boomsense::fuzz::as_text(data, size);
  bc::ReferenceLayout long_layout;
  long_layout.length_bytes = 16;
  bc::ReferenceDecoder plain;
  bc::TransportParams tp;
  tp.own_address = 0x25;
  tp.max_sessions = 4;
  bc::ReferenceDecoder transported(long_layout, tp);
  std::vector<bc::CanFrame> to_send;

  uint64_t frames = 0, bad = 0, first_bad = 0;
  boomsense::fuzz::for_each_line(text, [&](std::string_view line, uint64_t line_no) {
    bc::CandumpRecord record;
    const bc::CandumpError error = bc::parse_candump_line(line, record);
    if (error == bc::CandumpError::kSkip) return;
    if (error != bc::CandumpError::kOk) {
      if (bad++ == 0) first_bad = line_no;
      return;
    }
    ++frames;
    const bc::CanFrame& f = record.frame;
    FUZZ_CHECK(f.id <= (f.extended || f.error ? bc::kExtendedIdMask : bc::kStandardIdMask), "identifier too wide");
    FUZZ_CHECK(f.len <= (f.fd ? bc::kFdMaxLen : bc::kClassicMaxLen) || (f.remote && f.len <= 15),
               "length beyond the frame type");
    const std::string formatted = bc::format_candump_line(f, record.interface);
    FUZZ_CHECK(formatted.find('\n') == std::string::npos, "a formatted line holds a line break");
    bc::CandumpRecord back;
    FUZZ_CHECK(bc::parse_candump_line(formatted, back) == bc::CandumpError::kOk,
               "a formatted line is rejected: " + formatted);
    FUZZ_CHECK(back.frame == f && back.interface == record.interface,
               "a formatted line parses to another frame: " + formatted);

    for (auto* decoder : {&plain, &transported}) {
      if (const auto sample = decoder->push(f, &to_send)) {
        FUZZ_CHECK(std::isfinite(sample->t_s), "a reference sample at a non-finite time");
        for (const double q : {sample->q.q1_rad, sample->q.q2_rad, sample->q.q3_rad, sample->q.q4_m})
          FUZZ_CHECK(std::isnan(q) || std::isfinite(q), "an infinite joint value");
      }
    }
    if (to_send.size() > 1024) to_send.clear();
  });

  const auto& path = scratch.write(text);
  try {
    bc::CandumpReader strict(path, bc::CandumpBadLine::kFail);
    uint64_t n = 0;
    while (strict.next()) ++n;
    FUZZ_CHECK(bad == 0 && n == frames, "the strict reader disagrees with the line parser");
  } catch (const boomsense::protocol::ParseError& e) {
    FUZZ_CHECK(e.line() == first_bad, std::string("the error names another line: ") + e.what());
    FUZZ_CHECK(e.line() >= 1 && boomsense::fuzz::line_exists(e.line(), text), "the error names no line");
  }
  bc::CandumpReader lenient(path, bc::CandumpBadLine::kSkipAndCount);
  uint64_t n = 0;
  while (lenient.next()) ++n;
  FUZZ_CHECK(n == frames && lenient.bad_lines() == bad, "the lenient reader miscounted");
  return 0;
}
