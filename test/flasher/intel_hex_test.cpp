#include <gtest/gtest.h>

#include "boomsense/flasher/halfkay.hpp"
#include "boomsense/flasher/intel_hex.hpp"
#include "error_message.hpp"
#include "hex_writer.hpp"

namespace boomsense::flasher {
namespace {

using testing::Chunk;
using testing::teensy_program;
using testing::to_intel_hex;

std::string error_of(const std::string& text) {
  return boomsense::testing::error_message<HexError>([&] { parse_intel_hex(text, "fw.hex"); }, "no error");
}

TEST(IntelHex, GivenDataAcrossA64KiBBoundaryThenExtendedLinearAddressesApply) {
  std::vector<uint8_t> bytes(40);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>(i);
  const HexFile hex = parse_intel_hex(to_intel_hex({{0xFFF0, bytes}}), "x.hex");
  EXPECT_EQ(hex.min_address, 0xFFF0u);
  EXPECT_EQ(hex.end_address, 0xFFF0u + 40u);
  EXPECT_EQ(hex.data_bytes, 40u);
  size_t total = 0;
  for (const auto& s : hex.segments) total += s.bytes.size();
  EXPECT_EQ(total, 40u);
}

TEST(IntelHex, GivenCrLfLineEndsAndLowercaseThenParses) {
  const std::string text = ":0400000001020304f2\r\n:00000001FF\r\n";
  const HexFile hex = parse_intel_hex(text, "x.hex");
  ASSERT_EQ(hex.segments.size(), 1u);
  EXPECT_EQ(hex.segments[0].bytes, (std::vector<uint8_t>{1, 2, 3, 4}));
}

TEST(IntelHex, GivenSegmentAddressRecordThenBaseIsSegmentTimesSixteen) {
  const std::string text = ":020000021000EC\n:0100100042AD\n:00000001FF\n";
  const HexFile hex = parse_intel_hex(text, "x.hex");
  EXPECT_EQ(hex.min_address, 0x10010u);
}

TEST(IntelHex, GivenBadInputThenOneLineErrorNamesFileAndLine) {
  EXPECT_EQ(error_of(":0400000001020304F3\n:00000001FF\n"), "fw.hex:1: bad checksum");
  EXPECT_EQ(error_of(":0400000001020304F2\n"), "fw.hex: no end-of-file record (truncated file?)");
  EXPECT_EQ(error_of(":0400000001020304F2\n0400000001020304F2\n:00000001FF\n"),
            "fw.hex:2: record does not start with ':'");
  EXPECT_EQ(error_of(":04000000010203G4F2\n:00000001FF\n"), "fw.hex:1: not a hex digit in column 16");
  EXPECT_EQ(error_of(":0500000001020304F1\n:00000001FF\n"), "fw.hex:1: byte count 5 does not match the record length");
  EXPECT_EQ(error_of(":00000001FF\n:0400000001020304F2\n"), "fw.hex:2: data after the end-of-file record");
  EXPECT_EQ(error_of(":0400000601020304EC\n:00000001FF\n"), "fw.hex:1: unknown record type 6");
  EXPECT_EQ(error_of(":00000001FF\n"), "fw.hex: no data records");
  EXPECT_EQ(error_of(":0100000001FE\n:0100000002FD\n:00000001FF\n"),
            "fw.hex:2: address 0x0 given twice with different values");
  EXPECT_EQ(error_of(""), "fw.hex: no end-of-file record (truncated file?)");
}

TEST(IntelHex, GivenRandomlyCorruptedFilesThenOnlyHexErrorsNeverACrash) {
  // A small fuzz loop (fixed seed): flip, insert and delete characters of a
  // valid file; parsing must either succeed or throw HexError, and an image
  // built from a parse that succeeded must either succeed or throw FlashError.
  const std::string valid = to_intel_hex({{0, teensy_program(300)}, {0x10010, {1, 2, 3}}});
  uint32_t state = 12345;
  auto next = [&state] {
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    return state;
  };
  const char alphabet[] = ":0123456789ABCDEFabcdefXZ\n\r ";
  int parsed = 0;
  for (int round = 0; round < 3000; ++round) {
    std::string text = valid;
    const int edits = 1 + static_cast<int>(next() % 4);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const size_t pos = next() % text.size();
      const char c = alphabet[next() % (sizeof(alphabet) - 1)];
      switch (next() % 3) {
        case 0: text[pos] = c; break;
        case 1: text.insert(text.begin() + static_cast<long>(pos), c); break;
        default: text.erase(pos, 1); break;
      }
    }
    try {
      const HexFile hex = parse_intel_hex(text, "fuzz.hex");
      ++parsed;
      try {
        make_flash_image(hex, kMk20dx256, "fuzz.hex");
      } catch (const FlashError&) {}
    } catch (const HexError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);  // one line
    }
  }
  EXPECT_GT(parsed, 0);  // some edits (e.g. in whitespace) keep the file valid
}

TEST(IntelHex, GivenMissingFileThenErrorNamesIt) { EXPECT_THROW(read_intel_hex_file("/nonexistent/fw.hex"), HexError); }

FlashImage image_of(const std::vector<Chunk>& chunks) {
  return make_flash_image(parse_intel_hex(to_intel_hex(chunks), "fw.hex"), kMk20dx256, "fw.hex");
}

std::string image_error(const std::vector<Chunk>& chunks) {
  return boomsense::testing::error_message<FlashError>([&] { image_of(chunks); }, "no error");
}

TEST(FlashImage, GivenImageLargerThanFlashThenOversizeError) {
  EXPECT_EQ(image_error({{0, teensy_program(64)}, {0x3FFF0, std::vector<uint8_t>(32, 1)}}),
            "fw.hex: data up to 0x0004000F does not fit the 256 KiB flash of the MK20DX256");
}

TEST(FlashImage, GivenImageForAnotherChipThenSaysSo) {
  // Teensy 3.6 (MK66FX1M0): stack at the top of its 256 KiB SRAM.
  EXPECT_EQ(image_error({{0, teensy_program(64, 0x20030000u)}}),
            "fw.hex: initial stack pointer 0x20030000 is outside the MK20DX256 SRAM: image built for another chip");
  // Teensy 4.x: FlexSPI flash at 0x60000000.
  EXPECT_NE(image_error({{0x60000000u, teensy_program(64)}}).find("i.MX RT"), std::string::npos);
  // Reset vector not Thumb.
  EXPECT_NE(image_error({{0, teensy_program(64, 0x20008000u, 0x1BC)}}).find("reset vector 0x000001BC"),
            std::string::npos);
  // No vector table.
  EXPECT_NE(image_error({{0x400, teensy_program(64)}}).find("no vector table"), std::string::npos);
}

TEST(BlockPlan, GivenSparseImageThenBlockZeroAlwaysAndBlankBlocksSkipped) {
  std::vector<uint8_t> blank(1024, 0xFF);
  const FlashImage image = image_of({{0, teensy_program(2500)}, {0x2000, blank}, {0x8000 + 5, {1, 2, 3}}});
  EXPECT_EQ(plan_blocks(image, kMk20dx256), (std::vector<uint32_t>{0, 0x400, 0x800, 0x8000}));
}

TEST(BlockPlan, GivenBlockReportThenAddressLittleEndianAndDataAfterHeader) {
  const FlashImage image = image_of({{0, teensy_program(0x10000 + 8)}});
  const auto report = block_report(image, kMk20dx256, 0x10400);
  ASSERT_EQ(report.size(), 1088u);
  EXPECT_EQ(report[0], 0x00);
  EXPECT_EQ(report[1], 0x04);
  EXPECT_EQ(report[2], 0x01);
  EXPECT_EQ(report[64], image.bytes[0x10400]);
  const auto boot = boot_report(kMk20dx256);
  EXPECT_EQ(boot[0], 0xFF);
  EXPECT_EQ(boot[3], 0x00);
}

FlashImage with_bytes_at(uint32_t address, const std::string& bytes, size_t program_size = 4096) {
  std::vector<uint8_t> program = testing::teensy_program(program_size);
  std::copy(bytes.begin(), bytes.end(), program.begin() + address);
  return make_flash_image(parse_intel_hex(testing::to_intel_hex({{0, program}}), "fw.hex"), kMk20dx256, "fw.hex");
}

TEST(FirmwareVersion, GivenVersionRecordThenReadsUpToItsNul) {
  using namespace std::string_literals;
  EXPECT_EQ(firmware_version(with_bytes_at(0x800, "boomsense-imu version 0.1.0+g0123456789\0"s)), "0.1.0+g0123456789");
}

TEST(FirmwareVersion, GivenNoRecordOrABrokenOneThenEmptyOrTheNextGoodOne) {
  using namespace std::string_literals;
  EXPECT_EQ(firmware_version(with_bytes_at(0x800, "no record here"s)), "");
  // Not NUL-terminated (a blank, then other bytes), or empty: not a record.
  EXPECT_EQ(firmware_version(with_bytes_at(0x800, "boomsense-imu version 1.0 trailing\0"s)), "");
  EXPECT_EQ(firmware_version(with_bytes_at(0x800, "boomsense-imu version \0"s)), "");
  // A broken occurrence first (e.g. a string that quotes the tag), then the record.
  EXPECT_EQ(firmware_version(with_bytes_at(0x800, "boomsense-imu version \x01" "boomsense-imu version 2.0\0"s)), "2.0");
  // Running into the end of the image.
  EXPECT_EQ(firmware_version(with_bytes_at(4096 - 25, "boomsense-imu version 3.0"s)), "");
}

}  // namespace
}  // namespace boomsense::flasher
