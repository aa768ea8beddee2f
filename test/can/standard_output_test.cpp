// The standard J1939 messages (can/standard_output.hpp): SSI2, ARI and ACCS
// decoded by a reader written from the parameter definitions (start
// position "byte.bit" counted from 1, length in bits, resolution, offset;
// the raw values 0xFB.. of each width are indicators), never by the
// encoder's code; the figure of merit from the quality flags; Request and
// NACK frames; the [can.output] keys that choose the messages.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "boomsense/can/j1939.hpp"
#include "boomsense/can/pose_output.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/can/standard_output.hpp"

#include "pose_output_toml_error.hpp"

namespace bc = boomsense::can;

namespace {

// A parameter as the standard tables give it: start position "B.b" (byte
// B counted from 1, bit b counted from 1 at the least significant bit),
// length in bits; multi-byte values little-endian.
struct Spn {
  int start_byte;  // 1-based
  int start_bit;   // 1-based
  int bits;
  double resolution;
  double offset;
};

uint64_t raw_of(const bc::CanFrame& f, const Spn& s) {
  uint64_t all = 0;
  for (int i = 0; i < 8; ++i) all |= static_cast<uint64_t>(f.data[static_cast<size_t>(i)]) << (8 * i);
  const int first = (s.start_byte - 1) * 8 + (s.start_bit - 1);
  return (all >> first) & ((uint64_t{1} << s.bits) - 1);
}

// The value, or nullopt for raw values in the indicator range (the top
// 1/64 of the range: 0xFB00.. for 16 bits, 0xFB0000.. for 24 bits).
std::optional<double> value_of(const bc::CanFrame& f, const Spn& s) {
  const uint64_t raw = raw_of(f, s);
  const uint64_t valid_max = (uint64_t{0xFA} << (s.bits - 8)) | ((uint64_t{1} << (s.bits - 8)) - 1);
  if (raw > valid_max) return std::nullopt;
  return static_cast<double>(raw) * s.resolution + s.offset;
}

// SSI2, PGN 61481 (SAE J1939-71 / J1939DA).
constexpr Spn kSpn4976PitchExt{1, 1, 24, 1.0 / 32768.0, -250.0};
constexpr Spn kSpn4977RollExt{4, 1, 24, 1.0 / 32768.0, -250.0};
constexpr Spn kSpn4978PitchComp{7, 1, 2, 1, 0};
constexpr Spn kSpn4979PitchFom{7, 3, 2, 1, 0};
constexpr Spn kSpn4980RollComp{7, 5, 2, 1, 0};
constexpr Spn kSpn4981RollFom{7, 7, 2, 1, 0};
constexpr Spn kSpn4982Latency{8, 1, 8, 0.5, 0};  // ms
// ARI, PGN 61482.
constexpr Spn kPitchRate{1, 1, 16, 1.0 / 128.0, -250.0};
constexpr Spn kRollRate{3, 1, 16, 1.0 / 128.0, -250.0};
constexpr Spn kYawRate{5, 1, 16, 1.0 / 128.0, -250.0};
constexpr Spn kPitchRateFom{7, 1, 2, 1, 0};
constexpr Spn kRollRateFom{7, 3, 2, 1, 0};
constexpr Spn kYawRateFom{7, 5, 2, 1, 0};
constexpr Spn kRateLatency{8, 1, 8, 0.5, 0};
// ACCS, PGN 61485.
constexpr Spn kLateral{1, 1, 16, 0.01, -320.0};
constexpr Spn kLongitudinal{3, 1, 16, 0.01, -320.0};
constexpr Spn kVertical{5, 1, 16, 0.01, -320.0};
constexpr Spn kLateralFom{7, 1, 2, 1, 0};
constexpr Spn kLongitudinalFom{7, 3, 2, 1, 0};
constexpr Spn kVerticalFom{7, 5, 2, 1, 0};

}  // namespace

TEST(StandardOutput, GivenASlopeReadingThenTheSpnReaderGetsPitchRollFlagsAndLatencyBack) {
  bc::SlopeReading r;
  r.pitch_deg = 23.91;
  r.roll_deg = -1.5;
  r.pitch_fom = bc::FigureOfMerit::kFullyFunctional;
  r.roll_fom = bc::FigureOfMerit::kDegraded;
  r.latency_s = 0.0123;
  const bc::CanFrame f = bc::standard_frame(bc::kPgnSlopeSensor2, 3, 0xB1, bc::encode_ssi2(r), 1);
  // Identifier: priority 3, PGN 0xF029 (61481), source 0xB1.
  EXPECT_EQ(f.id, 0x0CF029B1u);
  EXPECT_EQ(bc::decode_j1939_id(f.id).pgn, 61481u);
  EXPECT_NEAR(*value_of(f, kSpn4976PitchExt), 23.91, 0.5 / 32768.0);
  EXPECT_NEAR(*value_of(f, kSpn4977RollExt), -1.5, 0.5 / 32768.0);
  EXPECT_EQ(raw_of(f, kSpn4978PitchComp), 1u);  // compensation on
  EXPECT_EQ(raw_of(f, kSpn4979PitchFom), 0u);
  EXPECT_EQ(raw_of(f, kSpn4980RollComp), 1u);
  EXPECT_EQ(raw_of(f, kSpn4981RollFom), 1u);
  EXPECT_NEAR(*value_of(f, kSpn4982Latency), 12.0, 0.5);
}

TEST(StandardOutput, GivenAngleBeyondTheRangeOrUnknownThenSaturatedOrNotAvailable) {
  bc::SlopeReading r;
  r.pitch_deg = 300.0;  // beyond 250.99 deg: the largest valid value
  r.roll_deg = std::nullopt;
  r.pitch_fom = bc::FigureOfMerit::kFullyFunctional;
  r.roll_fom = bc::FigureOfMerit::kFullyFunctional;
  r.latency_s = 1.0;  // beyond 125 ms: 125 ms
  const bc::CanFrame f = bc::standard_frame(bc::kPgnSlopeSensor2, 3, 0xB1, bc::encode_ssi2(r), 1);
  EXPECT_EQ(raw_of(f, kSpn4976PitchExt), 0xFAFFFFu);
  EXPECT_FALSE(value_of(f, kSpn4977RollExt).has_value());
  EXPECT_EQ(raw_of(f, kSpn4977RollExt), 0xFFFFFFu);
  EXPECT_EQ(raw_of(f, kSpn4981RollFom), 3u);  // not available with it
  EXPECT_NEAR(*value_of(f, kSpn4982Latency), 125.0, 1e-9);
  r.pitch_deg = -260.0;
  EXPECT_NEAR(*value_of(bc::standard_frame(bc::kPgnSlopeSensor2, 3, 0xB1, bc::encode_ssi2(r), 1), kSpn4976PitchExt),
              -250.0, 1e-9);
}

TEST(StandardOutput, GivenRatesAndAccelerationsThenTheSpnReaderGetsThemBack) {
  bc::RateReading w;
  w.pitch_degps = 12.5;
  w.roll_degps = -0.25;
  w.yaw_degps = 3.1;
  w.fom = bc::FigureOfMerit::kError;
  w.latency_s = 0.004;
  const bc::CanFrame fr = bc::standard_frame(bc::kPgnAngularRate, 3, 0xB2, bc::encode_ari(w), 1);
  EXPECT_EQ(fr.id, 0x0CF02AB2u);
  EXPECT_NEAR(*value_of(fr, kPitchRate), 12.5, 0.5 / 128);
  EXPECT_NEAR(*value_of(fr, kRollRate), -0.25, 0.5 / 128);
  EXPECT_NEAR(*value_of(fr, kYawRate), 3.1, 0.5 / 128);
  EXPECT_EQ(raw_of(fr, kPitchRateFom), 2u);
  EXPECT_EQ(raw_of(fr, kRollRateFom), 2u);
  EXPECT_EQ(raw_of(fr, kYawRateFom), 2u);
  EXPECT_NEAR(*value_of(fr, kRateLatency), 4.0, 1e-9);
  bc::AccelerationReading a;
  a.lateral_mps2 = 0.12;
  a.longitudinal_mps2 = -3.4;
  a.vertical_mps2 = 9.81;
  a.fom = bc::FigureOfMerit::kFullyFunctional;
  const bc::CanFrame fa = bc::standard_frame(bc::kPgnAcceleration, 3, 0xB3, bc::encode_accs(a), 1);
  EXPECT_EQ(fa.id, 0x0CF02DB3u);
  EXPECT_NEAR(*value_of(fa, kLateral), 0.12, 0.005);
  EXPECT_NEAR(*value_of(fa, kLongitudinal), -3.4, 0.005);
  EXPECT_NEAR(*value_of(fa, kVertical), 9.81, 0.005);
  EXPECT_EQ(raw_of(fa, kLateralFom), 0u);
  EXPECT_EQ(raw_of(fa, kLongitudinalFom), 0u);
  EXPECT_EQ(raw_of(fa, kVerticalFom), 0u);
}

TEST(StandardOutput, GivenTheQualityFlagsThenTheFigureOfMeritFollowsThem) {
  EXPECT_EQ(bc::figure_of_merit(true, false, false), bc::FigureOfMerit::kFullyFunctional);
  EXPECT_EQ(bc::figure_of_merit(true, false, true), bc::FigureOfMerit::kDegraded);
  EXPECT_EQ(bc::figure_of_merit(true, true, false), bc::FigureOfMerit::kError);
  EXPECT_EQ(bc::figure_of_merit(true, true, true), bc::FigureOfMerit::kError);  // stale outranks
  EXPECT_EQ(bc::figure_of_merit(false, false, false), bc::FigureOfMerit::kNotAvailable);
}

TEST(StandardOutput, GivenRequestsThenDecodedAndAnsweredByTheAddressesTheyName) {
  const bc::CanFrame global = bc::request_frame(bc::kPgnAddressClaimed, 0x27, 0xFF, 5);
  EXPECT_EQ(global.id, 0x18EAFF27u);  // priority 6, PF 0xEA, to global, from 0x27
  EXPECT_EQ(global.len, 3);
  EXPECT_EQ(global.data[0], 0x00);
  EXPECT_EQ(global.data[1], 0xEE);
  EXPECT_EQ(global.data[2], 0x00);
  const auto r = bc::decode_request(global);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->pgn, bc::kPgnAddressClaimed);
  EXPECT_EQ(r->requester, 0x27);
  const std::vector<uint8_t> ours{0xB0, 0xB1, 0xB2};
  EXPECT_EQ(bc::addressed(*r, ours), ours);
  const auto to_b1 = bc::decode_request(bc::request_frame(bc::kPgnAddressClaimed, 0x27, 0xB1, 5));
  ASSERT_TRUE(to_b1.has_value());
  EXPECT_EQ(bc::addressed(*to_b1, ours), std::vector<uint8_t>{0xB1});
  const auto to_other = bc::decode_request(bc::request_frame(bc::kPgnAddressClaimed, 0x27, 0x80, 5));
  EXPECT_TRUE(bc::addressed(*to_other, ours).empty());
  // Not a request: an address claim, a short frame.
  EXPECT_FALSE(bc::decode_request(bc::address_claim_frame(0xB0, 1, 5)).has_value());
  bc::CanFrame shorter = global;
  shorter.len = 2;
  EXPECT_FALSE(bc::decode_request(shorter).has_value());
  const bc::CanFrame nack = bc::nack_frame(0xB1, 0x27, 0xFEF1, 5);
  EXPECT_EQ(nack.id, 0x18E8FFB1u);
  EXPECT_EQ(nack.data[0], 1);
  EXPECT_EQ(nack.data[4], 0x27);
  EXPECT_EQ(nack.data[5], 0xF1);
  EXPECT_EQ(nack.data[6], 0xFE);
}

TEST(StandardOutput, GivenMessagesStandardThenThreeSensorsWithTheirOwnAddressesAndNames) {
  const bc::PoseOutputConfig c = bc::parse_pose_output_toml(
      "[can.output]\nmessages = [\"proprietary\", \"standard\"]\n", "crane.toml", bc::ReferenceLayout{});
  EXPECT_TRUE(c.proprietary);
  ASSERT_EQ(c.sensors.size(), 3u);
  EXPECT_EQ(c.sensors[0].unit, 4);
  EXPECT_EQ(c.sensors[1].unit, 3);
  EXPECT_EQ(c.sensors[2].unit, 2);
  EXPECT_EQ(c.sensors[0].source, 0xB1);
  EXPECT_EQ(c.sensors[2].source, 0xB3);
  EXPECT_NE(c.sensors[0].name, c.sensors[1].name);
  EXPECT_NE(c.sensors[0].name, c.name);
  EXPECT_EQ(bc::output_addresses(c), (std::vector<uint8_t>{0xB0, 0xB1, 0xB2, 0xB3}));
  // The default stays as before: the proprietary message alone.
  const bc::PoseOutputConfig d = bc::parse_pose_output_toml("version = 1\n", "crane.toml", bc::ReferenceLayout{});
  EXPECT_TRUE(d.proprietary);
  EXPECT_TRUE(d.sensors.empty());
  const bc::PoseOutputConfig s = bc::parse_pose_output_toml(
      "[can.output]\nmessages = [\"standard\"]\n[[can.output.sensor]]\nunit = 3\nsource_address = 0xC0\n"
      "name = 0x2000FF08000B05E6\npriority = 2\n",
      "crane.toml", bc::ReferenceLayout{});
  EXPECT_FALSE(s.proprietary);
  ASSERT_EQ(s.sensors.size(), 1u);
  EXPECT_EQ(s.sensors[0].unit, 3);
  EXPECT_EQ(s.sensors[0].source, 0xC0);
  EXPECT_EQ(s.sensors[0].name, 0x2000FF08000B05E6ull);
  EXPECT_EQ(s.sensors[0].priority, 2);
}

TEST(StandardOutput, GivenABadStandardTableThenRefusedNamingFileLineAndReason) {
  EXPECT_EQ(pose_output_toml_error("[can.output]\nmessages = [\"both\"]\n"),
            "crane.toml:2: can.output.messages: 'both' is not \"proprietary\" or \"standard\" (each at most once)");
  EXPECT_EQ(pose_output_toml_error("[can.output]\nmessages = []\n"),
            "crane.toml:2: can.output.messages must be a list of \"proprietary\" and \"standard\"");
  EXPECT_EQ(pose_output_toml_error("[can.output]\nmessages = [\"standard\"]\n[[can.output.sensor]]\nunit = 5\n"),
            "crane.toml:4: can.output.sensor 1: unit must be an integer 2..4");
  EXPECT_EQ(pose_output_toml_error("[can.output]\nmessages = [\"standard\"]\n[[can.output.sensor]]\nunti = 3\n"),
            "crane.toml:4: unknown key 'can.output.sensor.unti' (unit, source_address, name, priority)");
  EXPECT_EQ(pose_output_toml_error("[can.output]\n[[can.output.sensor]]\nunit = 3\n"),
            "crane.toml:2: can.output.sensor needs messages = [..., \"standard\"]");
  // Two sensors on one address, a sensor on the proprietary message's or the ECU's.
  EXPECT_NE(
      pose_output_toml_error("[can.output]\nmessages = [\"standard\"]\n[[can.output.sensor]]\nsource_address = 0xC0\n"
                             "[[can.output.sensor]]\nsource_address = 0xC0\n")
          .find("taken by another message"),
      std::string::npos);
  EXPECT_NE(pose_output_toml_error("[can.output]\nmessages = [\"proprietary\", \"standard\"]\n[[can.output.sensor]]\n"
                                   "source_address = 0xB0\n")
                .find("taken by another message"),
            std::string::npos);
  EXPECT_NE(
      pose_output_toml_error("[can.output]\nmessages = [\"standard\"]\n[[can.output.sensor]]\nsource_address = 0x80\n")
          .find("is the ECU's"),
      std::string::npos);
  EXPECT_NE(
      pose_output_toml_error("[can.output]\nmessages = [\"standard\"]\n[[can.output.sensor]]\nsource_address = 250\n")
          .find("reserved by J1939"),
      std::string::npos);
}
