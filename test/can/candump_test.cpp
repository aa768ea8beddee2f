#include "boomsense/can/candump.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <random>

namespace bc = boomsense::can;

namespace {
bc::CandumpRecord parse_ok(std::string_view line) {
  bc::CandumpRecord r;
  const bc::CandumpError e = bc::parse_candump_line(line, r);
  EXPECT_EQ(e, bc::CandumpError::kOk) << line << ": " << bc::to_string(e);
  return r;
}
bc::CandumpError parse_err(std::string_view line) {
  bc::CandumpRecord r;
  return bc::parse_candump_line(line, r);
}
}  // namespace

TEST(Candump, ParsesTheInterfaceExampleLine) {
  const auto r = parse_ok("(1700000000.123456) can0 0CFF1080#11223344AABBCCDD");
  EXPECT_EQ(r.frame.t_us, 1700000000123456LL);
  EXPECT_EQ(r.interface, "can0");
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0x0CFF1080u);
  ASSERT_EQ(r.frame.len, 8);
  const uint8_t expected[8] = {0x11, 0x22, 0x33, 0x44, 0xAA, 0xBB, 0xCC, 0xDD};
  for (size_t i = 0; i < 8; ++i) EXPECT_EQ(r.frame.data[i], expected[i]);
}

TEST(Candump, ThreeDigitIdentifierIsStandardAndEightIsExtendedEvenWhenSmall) {
  const auto sff = parse_ok("(1.000001) vcan0 123#");
  EXPECT_FALSE(sff.frame.extended);
  EXPECT_EQ(sff.frame.id, 0x123u);
  EXPECT_EQ(sff.frame.len, 0);
  const auto eff = parse_ok("(1.000001) vcan0 00000123#00");
  EXPECT_TRUE(eff.frame.extended);
  EXPECT_EQ(eff.frame.id, 0x123u);
}

TEST(Candump, AcceptsRemoteFdDottedDataLen8DlcAndErrorFrames) {
  const auto rtr = parse_ok("(2.5) can1 18EAFF00#R3");
  EXPECT_TRUE(rtr.frame.remote);
  EXPECT_EQ(rtr.frame.len, 3);
  EXPECT_EQ(rtr.frame.t_us, 2500000);
  const auto fd = parse_ok("(2.000000) can1 123##1" + std::string(24, 'A'));
  EXPECT_TRUE(fd.frame.fd);
  EXPECT_EQ(fd.frame.fd_flags, 1);
  EXPECT_EQ(fd.frame.len, 12);
  const auto dotted = parse_ok("(2.000000) can1 123#11.22.33");
  EXPECT_EQ(dotted.frame.len, 3);
  EXPECT_EQ(dotted.frame.data[2], 0x33);
  const auto dlc = parse_ok("(2.000000) can1 123#1122334455667788_C");
  EXPECT_EQ(dlc.frame.len, 8);
  const auto err = parse_ok("(2.000000) can1 20000004#0004000000000000");
  EXPECT_TRUE(err.frame.error);
  EXPECT_FALSE(err.frame.extended);
}

TEST(Candump, ToleratesCrLfAndSkipsCommentsAndBlanks) {
  EXPECT_EQ(parse_ok("(1.000000) can0 123#AB\r\n").frame.data[0], 0xAB);
  EXPECT_EQ(parse_err(""), bc::CandumpError::kSkip);
  EXPECT_EQ(parse_err("   "), bc::CandumpError::kSkip);
  EXPECT_EQ(parse_err("# candump log"), bc::CandumpError::kSkip);
}

TEST(Candump, ReturnsTypedErrorsForMalformedLines) {
  EXPECT_EQ(parse_err("1700000000.123456 can0 123#00"), bc::CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(1700000000) can0 123#00"), bc::CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(17x.5) can0 123#00"), bc::CandumpError::kBadTimestamp);
  EXPECT_EQ(parse_err("(1.5) 123#00"), bc::CandumpError::kMissingInterface);
  EXPECT_EQ(parse_err("(1.5) can0 12300"), bc::CandumpError::kMissingSeparator);
  EXPECT_EQ(parse_err("(1.5) can0 1234#00"), bc::CandumpError::kBadIdentifier);
  EXPECT_EQ(parse_err("(1.5) can0 800#00"), bc::CandumpError::kBadIdentifier);
  EXPECT_EQ(parse_err("(1.5) can0 4CFF1080#00"), bc::CandumpError::kBadIdentifier);
  EXPECT_EQ(parse_err("(1.5) can0 12G#00"), bc::CandumpError::kBadIdentifier);
  EXPECT_EQ(parse_err("(1.5) can0 123#0"), bc::CandumpError::kBadData);
  EXPECT_EQ(parse_err("(1.5) can0 123#0Z"), bc::CandumpError::kBadData);
  EXPECT_EQ(parse_err("(1.5) can0 123#112233445566778899"), bc::CandumpError::kTooLong);
  EXPECT_EQ(parse_err("(1.5) can0 123##0112233445566778899"), bc::CandumpError::kTooLong);  // 9: no FD length
  EXPECT_EQ(parse_err("(1.5) can0 123#R9"), bc::CandumpError::kBadRemote);
  EXPECT_EQ(parse_err("(1.5) can0 123#1122_C"), bc::CandumpError::kBadDlcSuffix);
  EXPECT_EQ(parse_err("(1.5) can0 123#00 garbage"), bc::CandumpError::kTrailingCharacters);
}

TEST(Candump, FormatsWhatItParses) {
  for (const char* line : {"(1700000000.123456) can0 0CFF1080#11223344AABBCCDD", "(0000000001.000001) vcan0 123#",
                           "(0000000002.500000) can1 18EAFF00#R3", "(0000000002.000000) can1 123##1AABB"}) {
    const auto r = parse_ok(line);
    const std::string again = bc::format_candump_line(r.frame, r.interface);
    EXPECT_EQ(parse_ok(again).frame, r.frame) << line << " -> " << again;
  }
  bc::CanFrame f;
  f.t_us = 1700000000123456LL;
  f.extended = true;
  f.id = 0x0CFF1080;
  f.len = 2;
  f.data[0] = 0x0A;
  f.data[1] = 0xF0;
  EXPECT_EQ(bc::format_candump_line(f, "can0"), "(1700000000.123456) can0 0CFF1080#0AF0");
}

// Fuzz-style: random mutations of valid lines never crash, never read out of
// bounds (ASan preset), and anything accepted formats and re-parses the same.
TEST(Candump, RandomlyMutatedLinesNeverCrashAndAcceptedOnesRoundTrip) {
  std::mt19937 rng(7);
  const std::string seeds[] = {"(1700000000.123456) can0 0CFF1080#11223344AABBCCDD", "(1.5) vcan0 123#R",
                               "(2.000000) can1 123##1AABB", "(2.0) c 1FFFFFFF#11.22_9"};
  const std::string alphabet = "()#.R_ 0123456789ABCDEFabcdefxZ\t\r\n-";
  int accepted = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string s = seeds[static_cast<size_t>(iter) % 4];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const size_t pos = s.empty() ? 0 : rng() % s.size();
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0:
          if (!s.empty()) s[pos] = c;
          break;
        case 1: s.insert(s.begin() + static_cast<std::ptrdiff_t>(pos), c); break;
        default:
          if (!s.empty()) s.erase(pos, 1 + rng() % 3);
          break;
      }
    }
    bc::CandumpRecord r;
    if (bc::parse_candump_line(s, r) == bc::CandumpError::kOk) {
      ++accepted;
      bc::CandumpRecord again;
      ASSERT_EQ(bc::parse_candump_line(bc::format_candump_line(r.frame, r.interface), again), bc::CandumpError::kOk)
          << s;
      EXPECT_EQ(again.frame, r.frame) << s;
    }
  }
  EXPECT_GT(accepted, 100);
}

TEST(CandumpReader, SkipsAndCountsBadLinesNamingFileAndLine) {
  const auto path =
      std::filesystem::temp_directory_path() / ("boomsense_candump_" + std::to_string(::getpid()) + ".log");
  {
    std::ofstream out(path);
    out << "(1.000000) can0 123#00\n";
    out << "this is not a frame\n";
    out << "\n";
    out << "(2.000000) can0 0CFF1080#0000000000000000\n";
  }
  bc::CandumpReader reader(path);
  int frames = 0;
  while (reader.next()) ++frames;
  EXPECT_EQ(frames, 2);
  EXPECT_EQ(reader.bad_lines(), 1u);
  EXPECT_EQ(reader.first_bad_line(), path.string() + ":2: missing or malformed timestamp '(seconds.fraction)'");

  bc::CandumpReader strict(path, bc::CandumpBadLine::kFail);
  ASSERT_TRUE(strict.next());
  EXPECT_THROW(strict.next(), std::runtime_error);
  std::filesystem::remove(path);
  EXPECT_THROW(bc::CandumpReader("/nonexistent/can.log"), std::runtime_error);
}
