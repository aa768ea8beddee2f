// Intel HEX (Intel "Hexadecimal Object File Format Specification", rev. A,
// 1988): record types 00 data, 01 end of file, 02 extended segment address,
// 03 start segment address, 04 extended linear address, 05 start linear
// address. Host only.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "boomsense/protocol/files.hpp"

namespace boomsense::flasher {

// "NAME:LINE: reason" (or "NAME: reason"), one line: the project's typed
// parse error (file, line, reason).
class HexError : public protocol::ParseError {
 public:
  using protocol::ParseError::ParseError;
};

struct HexSegment {
  uint32_t address = 0;
  std::vector<uint8_t> bytes;
};

struct HexFile {
  std::vector<HexSegment> segments;  // in file order, one per data record run
  uint32_t min_address = 0;
  uint32_t end_address = 0;  // one past the highest data byte
  size_t data_bytes = 0;
};

// Strict parser: every line a record, checksums right, an end-of-file record
// last, no data byte given twice with different values. `name` is used in
// error messages.
HexFile parse_intel_hex(std::string_view text, std::string_view name);
HexFile read_intel_hex_file(const std::string& path);

}  // namespace boomsense::flasher
