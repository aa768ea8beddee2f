#include "boomsense/can/reference.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <random>

#include "boomsense/can/j1939.hpp"
#include "error_message.hpp"

namespace bc = boomsense::can;
namespace fs = std::filesystem;

namespace {
bc::CanFrame frame_of(std::string_view line) {
  bc::CandumpRecord r;
  EXPECT_EQ(bc::parse_candump_line(line, r), bc::CandumpError::kOk) << line;
  return r.frame;
}

// What parse_reference_layout_toml says of a crane.toml text, or empty when
// it takes it.
std::string layout_error(const std::string& toml) {
  return boomsense::testing::error_message([&] { bc::parse_reference_layout_toml(toml, "crane.toml"); });
}

fs::path write_temp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("boomsense_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST(Reference, DefaultIdentifierIsTheInterfaceOne) { EXPECT_EQ(bc::ReferenceLayout{}.identifier(), 0x0CFF1080u); }

TEST(Reference, DecodesSignedAnglesAndUnsignedExtensionLittleEndian) {
  // q1 = 0x2211 = 8721 -> 0.8721 rad; q2 = 0xFF38 = -200 -> -0.02 rad;
  // q3 = 0x8000 = -32768 -> -3.2768 rad; q4 = 0xFFFF = 65535 mm.
  bc::ReferenceDecoder d;
  const auto s = d.push(frame_of("(1700000000.123456) can0 0CFF1080#112238FF0080FFFF"));
  ASSERT_TRUE(s.has_value());
  EXPECT_DOUBLE_EQ(s->t_s, 1700000000.123456);
  EXPECT_NEAR(s->q.q1_rad, 0.8721, 1e-12);
  EXPECT_NEAR(s->q.q2_rad, -0.02, 1e-12);
  EXPECT_NEAR(s->q.q3_rad, -3.2768, 1e-12);
  EXPECT_NEAR(s->q.q4_m, 65.535, 1e-12);
}

TEST(Reference, IgnoresSamePgnFromAnotherSourceOtherPriorityStandardIdsAndShortFrames) {
  bc::ReferenceDecoder d;
  EXPECT_FALSE(d.push(frame_of("(1.0) can0 0CFF1081#1122334455667788")));  // source 0x81
  EXPECT_FALSE(d.push(frame_of("(1.0) can0 18FF1080#1122334455667788")));  // priority 6
  EXPECT_FALSE(d.push(frame_of("(1.0) can0 0CFF1180#1122334455667788")));  // PGN 0xFF11
  EXPECT_FALSE(d.push(frame_of("(1.0) can0 080#1122334455667788")));       // 11-bit
  EXPECT_FALSE(d.push(frame_of("(1.0) can0 0CFF1080#R")));                 // remote request
  EXPECT_FALSE(d.push(frame_of("(1.0) can0 0CFF1080#112233")));            // 3 bytes
  EXPECT_EQ(d.stats().ignored, 5u);
  EXPECT_EQ(d.stats().wrong_length, 1u);
  EXPECT_EQ(d.stats().matched, 0u);
}

TEST(Reference, EncodeThenDecodeRoundsToOneBit) {
  const bc::ReferenceLayout layout;
  const boomsense::crane::JointState s{1.23456, -0.5, 2.0, 4.2};
  const auto bytes = bc::encode_reference_payload(layout, s);
  const auto back = *bc::decode_reference_payload(layout, bytes.data(), bytes.size(), 5);
  EXPECT_DOUBLE_EQ(back.t_s, 5e-6);
  EXPECT_NEAR(back.q.q1_rad, s.q1_rad, 0.5e-4);
  EXPECT_NEAR(back.q.q2_rad, s.q2_rad, 0.5e-4);
  EXPECT_NEAR(back.q.q3_rad, s.q3_rad, 0.5e-4);
  EXPECT_NEAR(back.q.q4_m, s.q4_m, 0.5e-3);
}

TEST(Reference, ConfiguredLongLayoutArrivesByBamAndIsDecoded) {
  // GIVEN an ECU that sends 16 bytes (32-bit angles) by BAM from 0x90 on PGN 0xFF40
  const std::string toml = R"(
[can.reference]
priority = 6
pgn = 0xFF40
source_address = 0x90
length = 16
[can.reference.q1]
start_byte = 0
width = 4
scale = 1e-6
[can.reference.q2]
start_byte = 4
width = 4
scale = 1e-6
[can.reference.q3]
start_byte = 8
width = 4
scale = 1e-6
[can.reference.q4]
start_byte = 12
width = 4
signed = false
scale = 1e-4
)";
  const bc::ReferenceLayout layout = bc::parse_reference_layout_toml(toml, "crane.toml");
  EXPECT_EQ(layout.identifier(), bc::encode_j1939_id({6, 0xFF40, 0x90, 0xFF}));
  const boomsense::crane::JointState truth{0.123456, -1.5, 0.75, 5.4321};
  const auto bytes = bc::encode_reference_payload(layout, truth);
  bc::ReferenceDecoder d(layout);
  std::optional<boomsense::crane::JointReference> got;
  for (const auto& f : bc::make_bam_frames(0xFF40, 0x90, bytes, 1000, 50000))
    if (auto s = d.push(f)) got = s;
  // WHEN the BAM's last packet arrives THEN the sample is decoded at its time
  ASSERT_TRUE(got.has_value());
  EXPECT_DOUBLE_EQ(got->t_s, (1000 + 3 * 50000) * 1e-6);
  EXPECT_NEAR(got->q.q1_rad, 0.123456, 1e-9);
  EXPECT_NEAR(got->q.q2_rad, -1.5, 1e-9);
  EXPECT_NEAR(got->q.q4_m, 5.4321, 1e-9);
  // and the same PGN by BAM from another source is ignored
  bc::ReferenceDecoder d2(layout);
  for (const auto& f : bc::make_bam_frames(0xFF40, 0x91, bytes, 1000, 50000)) EXPECT_FALSE(d2.push(f));
}

TEST(Reference, TomlErrorsNameTheFileAndKey) {
  EXPECT_EQ(layout_error("[can.reference]\nsource_address = 300\n"),
            "crane.toml:2: can.reference.source_address must be an integer 0..253");
  EXPECT_EQ(layout_error("[can.reference.q4]\nstart_byte = 7\n"),
            "crane.toml:1: can.reference: q4 does not fit in the 8-byte message");
  EXPECT_THROW(bc::parse_reference_layout_toml("[can.reference\n", "x.toml"), std::runtime_error);
  EXPECT_EQ(bc::parse_reference_layout_toml("[units]\n1 = 5\n", "c.toml").identifier(), 0x0CFF1080u);
}

TEST(ReferenceLog, SortsOutOfOrderLinesDropsDuplicatesAndCountsBoth) {
  const auto path = write_temp("ref.log",
                               "(1700000000.000000) can0 0CFF1080#0100000000000000\n"
                               "(1700000000.020000) can0 0CFF1080#0300000000000000\n"
                               "(1700000000.010000) can0 0CFF1080#0200000000000000\n"
                               "(1700000000.020000) can0 0CFF1080#0300000000000000\n"
                               "(1700000000.015000) can0 18FEF100#FFFFFFFFFFFFFFFF\n"
                               "garbage line\n");
  const bc::ReferenceLog log = bc::load_reference_log(path);
  ASSERT_EQ(log.series.size(), 3u);
  EXPECT_DOUBLE_EQ(log.series.samples()[1].t_s, 1700000000.010000);
  EXPECT_EQ(log.out_of_order, 1u);
  EXPECT_EQ(log.duplicates, 1u);
  EXPECT_EQ(log.lines_bad, 1u);
  EXPECT_EQ(log.stats.ignored, 1u);
  // interpolation halfway between 2e-4 and 3e-4 rad
  EXPECT_NEAR(log.series.at(1700000000.015)->q1_rad, 2.5e-4, 1e-9);
  EXPECT_FALSE(log.series.at(1699999999.999999).has_value());
  fs::remove(path);
}

TEST(ReferenceLog, LogWithoutReferenceMessagesIsAOneLineErrorNamingFileAndIdentifier) {
  const auto path = write_temp("noref.log", "(1.000000) can0 18FEF100#FFFFFFFFFFFFFFFF\n(1.1) can0 0CFF1081#00\n");
  try {
    bc::load_reference_log(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              path.string() + ": no reference messages (identifier 0x0CFF1080) among 2 CAN frames");
  }
  fs::remove(path);
}

TEST(ReferenceLog, GivenBamTransportedReferencesAmongOtherTrafficWhenLoadedThenBothDecodedAndTheForeignFrameIgnored) {
  // GIVEN a log with other traffic and two 12-byte references sent by BAM
  bc::ReferenceLayout layout;
  layout.length_bytes = 12;
  layout.q4_m.start_byte = 10;
  std::string text = "(1.000000) can0 18FEF100#FFFFFFFFFFFFFFFF\n";
  for (int k = 0; k < 2; ++k) {
    const boomsense::crane::JointState s{0.1 * k, 0.2, 0.3, 4.0};
    for (const auto& f : bc::make_bam_frames(layout.pgn, layout.source, bc::encode_reference_payload(layout, s),
                                             2000000 + k * 1000000, 50000))
      text += bc::format_candump_line(f, "can0") + "\n";
  }
  const auto path = write_temp("bam.log", text);
  // WHEN the log is loaded with that layout
  const bc::ReferenceLog log = bc::load_reference_log(path, layout);
  // THEN both messages are there at the time of their last data packet
  const auto& samples = log.series.samples();
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_NEAR(samples[0].q.q1_rad, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(samples[0].t_s, (2000000 + 2 * 50000) * 1e-6);
  EXPECT_NEAR(samples[1].q.q1_rad, 0.1, 1e-12);
  EXPECT_NEAR(samples[1].q.q4_m, 4.0, 1e-12);
  // and the foreign frame was ignored, not an error
  EXPECT_EQ(log.stats.matched, 2u);
  EXPECT_EQ(log.stats.ignored, 1u);
  EXPECT_EQ(log.lines_bad, 0u);
  fs::remove(path);
}

// Issue 24: a key this project does not read is a typo, not a default taken
// silently; every level of [can], with the line of the key.
TEST(Reference, GivenAKeyThatIsNotKnownAtAnyLevelOfCanThenTheErrorNamesItAndItsLine) {
  EXPECT_EQ(layout_error("version = 1\n[can.reference]\nsourceaddress = 0x80\n"),
            "crane.toml:3: unknown key 'can.reference.sourceaddress' (priority, pgn, source_address, length, q1, q2, "
            "q3, q4)");
  EXPECT_EQ(layout_error("[can.reference.q2]\nscal = 1e-4\n"),
            "crane.toml:2: unknown key 'can.reference.q2.scal' (start_byte, width, signed, present, scale, offset)");
  EXPECT_EQ(layout_error("\n[can.outptu]\npgn = 0xFF11\n"),
            "crane.toml:2: unknown key 'can.outptu' (reference, output)");
  // [can.output] is checked whichever table a program reads.
  EXPECT_EQ(layout_error("[can.output]\nsourceaddress = 0xB1\n"),
            "crane.toml:2: unknown key 'can.output.sourceaddress' (priority, pgn, source_address, length, q1, q2, q3, "
            "q4, name, messages, sensor)");
  EXPECT_NE(layout_error("[can.reference]\nname = 5\n").find("unknown key 'can.reference.name'"), std::string::npos);
  EXPECT_NE(layout_error("[can]\nreference = 5\n").find("crane.toml:2: can.reference must be a table"),
            std::string::npos);
  EXPECT_TRUE(layout_error("[can.output]\nname = 5\n[can.output.q1]\npresent = false\n").empty());
}

TEST(Reference, GivenAJ1939NetworkManagementPgnThenItIsNotTakenForThePoseMessage) {
  for (const char* pgn : {"0xEE00", "0xEA00", "0xEB00", "0xEC00", "0xE800", "0xFED8"}) {
    const std::string e = layout_error(std::string("[can.reference]\npgn = ") + pgn + "\n");
    EXPECT_NE(e.find("crane.toml:2: can.reference.pgn"), std::string::npos) << e;
    EXPECT_NE(e.find("network-management"), std::string::npos) << e;
  }
  EXPECT_TRUE(bc::is_network_management_pgn(0xEEFF & 0xFF00));
  EXPECT_FALSE(bc::is_network_management_pgn(0x1EE00));  // data page 1: another PGN
  EXPECT_FALSE(bc::is_network_management_pgn(0xFF10));
  EXPECT_TRUE(layout_error("[can.reference]\npgn = 0xEF00\n").empty());  // proprietary A
}

TEST(Reference, GivenTwoSignalsInTheSameBytesThenRefusedNamingBothAndTheLine) {
  EXPECT_EQ(layout_error("[can.reference]\npgn = 0xFF10\n[can.reference.q2]\nstart_byte = 3\n"),
            "crane.toml:3: can.reference: q3 (bytes 4..5) overlaps q2 (bytes 3..4)");
  EXPECT_TRUE(layout_error("[can.reference.q3]\npresent = false\n[can.reference.q2]\nstart_byte = 3\n").empty());
}

// Fuzz-style: mutated layout documents either parse to a valid layout or fail
// with std::runtime_error; nothing else escapes and nothing crashes.
TEST(Reference, MutatedTomlLayoutsFailOnlyWithRuntimeError) {
  const std::string seed =
      "[can.reference]\npriority = 3\npgn = 0xFF10\nsource_address = 0x80\nlength = 8\n"
      "[can.reference.q4]\nstart_byte = 6\nwidth = 2\nsigned = false\nscale = 1e-3\noffset = 0.5\n";
  const std::string alphabet = "[]=.\"\n #0123456789xabcdefqtrue-+e_";
  std::mt19937 rng(13);
  int parsed = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    std::string s = seed;
    for (int e = 0; e < 1 + static_cast<int>(rng() % 3); ++e) {
      const size_t pos = rng() % s.size();
      if (rng() % 2)
        s[pos] = alphabet[rng() % alphabet.size()];
      else
        s.erase(pos, 1 + rng() % 4);
    }
    try {
      const bc::ReferenceLayout layout = bc::parse_reference_layout_toml(s, "fuzz.toml");
      bc::validate(layout);  // whatever parses is usable
      ++parsed;
    } catch (const std::runtime_error&) {}
  }
  EXPECT_GT(parsed, 100);
}
