#include "boomsense/flasher/intel_hex.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

namespace boomsense::flasher {
namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

[[noreturn]] void fail(std::string_view name, size_t line, const std::string& what) {
  throw HexError(std::string(name), line, what);
}

}  // namespace

HexFile parse_intel_hex(std::string_view text, std::string_view name) {
  HexFile file;
  std::map<uint32_t, uint8_t> seen;  // conflicts only; images are small (<= a few MiB)
  uint32_t base = 0;                 // from record 02 (segment << 4) or 04 (upper 16 bits)
  bool eof = false;
  size_t line_no = 0;
  size_t pos = 0;
  bool extend_segment = false;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
    if (line.empty()) continue;
    if (eof) fail(name, line_no, "data after the end-of-file record");
    if (line[0] != ':') fail(name, line_no, "record does not start with ':'");
    if (line.size() < 11 || (line.size() - 1) % 2 != 0)
      fail(name, line_no, "record too short or odd number of hex digits");
    std::vector<uint8_t> bytes;
    bytes.reserve((line.size() - 1) / 2);
    for (size_t i = 1; i + 1 < line.size(); i += 2) {
      const int hi = hex_digit(line[i]);
      const int lo = hex_digit(line[i + 1]);
      if (hi < 0 || lo < 0) fail(name, line_no, "not a hex digit in column " + std::to_string(hi < 0 ? i + 1 : i + 2));
      bytes.push_back(static_cast<uint8_t>(hi * 16 + lo));
    }
    const size_t count = bytes[0];
    if (bytes.size() != count + 5) {
      fail(name, line_no, "byte count " + std::to_string(count) + " does not match the record length");
    }
    unsigned sum = 0;
    for (uint8_t b : bytes) sum += b;
    if ((sum & 0xFFu) != 0) fail(name, line_no, "bad checksum");
    const uint32_t offset = (static_cast<uint32_t>(bytes[1]) << 8) | bytes[2];
    const uint8_t type = bytes[3];
    const uint8_t* data = bytes.data() + 4;
    switch (type) {
      case 0x00: {
        if (count == 0) break;
        HexSegment segment;
        // Segment addressing wraps inside its 64 KiB segment; linear does not.
        for (size_t i = 0; i < count; ++i) {
          const uint32_t address =
              extend_segment ? base + ((offset + i) & 0xFFFFu) : base + offset + static_cast<uint32_t>(i);
          if (address < base && !extend_segment) fail(name, line_no, "address beyond 4 GiB");
          auto [it, inserted] = seen.emplace(address, data[i]);
          if (!inserted && it->second != data[i]) {
            fail(
                name, line_no, "address 0x" + [&] {
                  std::ostringstream s;
                  s << std::hex << address;
                  return s.str();
                }() + " given twice with different values");
          }
          if (segment.bytes.empty() || address != segment.address + segment.bytes.size()) {
            if (!segment.bytes.empty()) file.segments.push_back(std::move(segment));
            segment = HexSegment{address, {}};
          }
          segment.bytes.push_back(data[i]);
        }
        file.segments.push_back(std::move(segment));
        break;
      }
      case 0x01:
        if (count != 0) fail(name, line_no, "end-of-file record with data");
        eof = true;
        break;
      case 0x02:
        if (count != 2) fail(name, line_no, "extended segment address record needs 2 data bytes");
        base = ((static_cast<uint32_t>(data[0]) << 8) | data[1]) << 4;
        extend_segment = true;
        break;
      case 0x04:
        if (count != 2) fail(name, line_no, "extended linear address record needs 2 data bytes");
        base = ((static_cast<uint32_t>(data[0]) << 8) | data[1]) << 16;
        extend_segment = false;
        break;
      case 0x03:
      case 0x05:
        if (count != 4) fail(name, line_no, "start address record needs 4 data bytes");
        break;  // the entry point is in the vector table on a Cortex-M
      default: fail(name, line_no, "unknown record type " + std::to_string(type));
    }
  }
  if (!eof) throw HexError(std::string(name), 0, "no end-of-file record (truncated file?)");
  if (seen.empty()) throw HexError(std::string(name), 0, "no data records");
  file.min_address = seen.begin()->first;
  file.end_address = seen.rbegin()->first + 1;
  file.data_bytes = seen.size();
  return file;
}

HexFile read_intel_hex_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw HexError(path, 0, "cannot open");
  std::ostringstream content;
  content << in.rdbuf();
  const std::string text = content.str();
  if (text.size() > 64u * 1024u * 1024u) throw HexError(path, 0, "larger than 64 MiB, not a firmware image");
  return parse_intel_hex(text, path);
}

}  // namespace boomsense::flasher
