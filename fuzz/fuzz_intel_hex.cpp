// Intel HEX images (firmware/flasher/intel_hex.hpp), the flasher's input.
// Byte 0 of the input: bit 0 set repairs every record's checksum first, so
// the fuzzer reaches past the checksum into the record semantics.
// Properties:
//  * an error names a line of the input (or the file as a whole: line 0);
//  * an accepted image: every segment lies inside [min_address,
//    end_address), end_address > min_address, data_bytes is the number of
//    distinct addresses, and the image written back as Intel HEX (by a
//    plain encoder here: type 04 and 00 records) parses to the same bytes.
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <system_error>

#include "boomsense/flasher/intel_hex.hpp"
#include "fuzz_support.hpp"

namespace bf = boomsense::flasher;

namespace {

// Rewrites the last two hex digits of every ':' line so the sum is 0 mod 256.
std::string repair_checksums(std::string text) {
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    size_t last = end;
    while (last > pos && (text[last - 1] == '\r' || text[last - 1] == ' ' || text[last - 1] == '\t')) --last;
    if (last - pos >= 11 && text[pos] == ':' && (last - pos - 1) % 2 == 0) {
      unsigned sum = 0;
      bool hex = true;
      for (size_t i = pos + 1; i + 3 < last + 1 && i + 2 < last; i += 2) {
        unsigned byte = 0;
        const auto [end_of, ec] = std::from_chars(text.data() + i, text.data() + i + 2, byte, 16);
        if (ec != std::errc() || end_of != text.data() + i + 2) hex = false;
        sum += byte;
      }
      if (hex) {
        char digits[3];
        std::snprintf(digits, sizeof digits, "%02X", (256u - (sum & 0xFFu)) & 0xFFu);
        text[last - 2] = digits[0];
        text[last - 1] = digits[1];
      }
    }
    pos = end + 1;
  }
  return text;
}

std::string record(uint8_t type, uint16_t offset, const uint8_t* bytes, size_t n) {
  std::string line = ":";
  unsigned sum = 0;
  auto put = [&](unsigned b) {
    char d[3];
    std::snprintf(d, sizeof d, "%02X", b & 0xFFu);
    line += d;
    sum += b;
  };
  put(static_cast<unsigned>(n));
  put(offset >> 8u);
  put(offset & 0xFFu);
  put(type);
  for (size_t i = 0; i < n; ++i) put(bytes[i]);
  put((256u - (sum & 0xFFu)) & 0xFFu);
  return line + "\n";
}

std::string encode(const std::map<uint32_t, uint8_t>& image) {
  std::string out;
  uint32_t upper = 0xFFFFFFFFu;
  for (auto it = image.begin(); it != image.end();) {
    const uint32_t address = it->first;
    if ((address >> 16) != upper) {
      upper = address >> 16;
      const uint8_t ext[2] = {static_cast<uint8_t>(upper >> 8), static_cast<uint8_t>(upper)};
      out += record(0x04, 0, ext, 2);
    }
    uint8_t run[16];
    size_t n = 0;
    while (it != image.end() && n < 16 && it->first == address + n && (it->first >> 16) == upper) {
      run[n++] = it->second;
      ++it;
    }
    out += record(0x00, static_cast<uint16_t>(address & 0xFFFFu), run, n);
  }
  return out + ":00000001FF\n";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const bool repair = (data[0] & 1) != 0;
  std::string text(boomsense::fuzz::as_text(data + 1, size - 1));
  if (repair) text = repair_checksums(std::move(text));
  bf::HexFile hex;
  try {
    hex = bf::parse_intel_hex(text, "fuzz.hex");
  } catch (const bf::HexError& e) {
    FUZZ_CHECK(boomsense::fuzz::line_exists(e.line(), text), std::string("error names no line: ") + e.what());
    return 0;
  }
  std::map<uint32_t, uint8_t> image;
  for (const auto& s : hex.segments) {
    FUZZ_CHECK(!s.bytes.empty(), "an empty segment");
    FUZZ_CHECK(s.address >= hex.min_address, "a segment below min_address");
    FUZZ_CHECK(uint64_t{s.address} + s.bytes.size() <= hex.end_address, "a segment beyond end_address");
    for (size_t i = 0; i < s.bytes.size(); ++i) image[s.address + static_cast<uint32_t>(i)] = s.bytes[i];
  }
  FUZZ_CHECK(hex.end_address > hex.min_address, "end_address not above min_address");
  FUZZ_CHECK(hex.data_bytes == image.size(), "data_bytes is not the number of addresses given");
  const bf::HexFile again = bf::parse_intel_hex(encode(image), "again.hex");
  std::map<uint32_t, uint8_t> image_again;
  for (const auto& s : again.segments)
    for (size_t i = 0; i < s.bytes.size(); ++i) image_again[s.address + static_cast<uint32_t>(i)] = s.bytes[i];
  FUZZ_CHECK(image_again == image, "the image written back parses to other bytes");
  return 0;
}
