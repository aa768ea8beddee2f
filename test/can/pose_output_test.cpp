// The pose as a J1939 message (can/pose_output.hpp): layout defaults and
// rules, the crane TOML's [can.output], address claims.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "boomsense/can/candump.hpp"
#include "boomsense/can/j1939.hpp"
#include "boomsense/can/pose_output.hpp"
#include "boomsense/can/reference.hpp"

#include "pose_output_toml_error.hpp"

namespace bc = boomsense::can;

TEST(PoseOutput, GivenNoTableThenDefaultsArePgnFF11FromB0AtPriority3AndDecodeWithTheReferenceCode) {
  const bc::PoseOutputConfig c = bc::parse_pose_output_toml("version = 1\n", "crane.toml", bc::ReferenceLayout{});
  EXPECT_EQ(c.layout.identifier(), 0x0CFF11B0u);
  boomsense::crane::JointState q;
  q.q1_rad = -0.5;
  q.q2_rad = 0.7312;
  q.q3_rad = -1.2;
  q.q4_m = 4.321;
  const bc::CanFrame f = bc::encode_pose_frame(c.layout, q, 1'700'000'000'123'456);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.len, 8);
  // Through the text format and back, as a logger and a reader on the bus see it.
  bc::CandumpRecord rec;
  ASSERT_EQ(bc::parse_candump_line(bc::format_candump_line(f, "can0"), rec), bc::CandumpError::kOk);
  EXPECT_EQ(rec.frame, f);
  const auto back = bc::decode_reference_payload(c.layout, rec.frame.data.data(), rec.frame.len, rec.frame.t_us);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->q.q1_rad, q.q1_rad, 0.5e-4);
  EXPECT_NEAR(back->q.q2_rad, q.q2_rad, 0.5e-4);
  EXPECT_NEAR(back->q.q3_rad, q.q3_rad, 0.5e-4);
  EXPECT_NEAR(back->q.q4_m, q.q4_m, 0.5e-3);
  EXPECT_DOUBLE_EQ(back->t_s, 1'700'000'000.123456);
  // The ECU's decoder does not take it for the reference.
  bc::ReferenceDecoder ecu;
  EXPECT_FALSE(ecu.push(f));
  EXPECT_EQ(ecu.stats().ignored, 1u);
}

TEST(PoseOutput, GivenATableThenItsKeysApplyAndTheNameIsRead) {
  const auto c = bc::parse_pose_output_toml(
      "[can.output]\npriority = 6\npgn = 0xFF42\nsource_address = 0x90\nname = 0x123456789\n", "crane.toml",
      bc::ReferenceLayout{});
  EXPECT_EQ(c.layout.identifier(), 0x18FF4290u);
  EXPECT_EQ(c.name, 0x123456789u);
}

TEST(PoseOutput, GivenAddressesTheEcuOrJ1939OwnThenRefusedNamingTheRule) {
  EXPECT_NE(pose_output_toml_error("[can.output]\nsource_address = 0x80\n").find("is the ECU's"), std::string::npos);
  EXPECT_NE(pose_output_toml_error("[can.output]\nsource_address = 250\n").find("reserved by J1939"),
            std::string::npos);
  EXPECT_NE(pose_output_toml_error("[can.output]\nsource_address = 255\n").find("can.output.source_address"),
            std::string::npos);
  EXPECT_NE(pose_output_toml_error("[can.output]\nlength = 9\n").find("one frame"), std::string::npos);
  EXPECT_NE(pose_output_toml_error("[can.output]\nname = \"x\"\n").find("can.output.name"), std::string::npos);
  EXPECT_NE(pose_output_toml_error("[can.output.q2]\nstart_byte = 7\n").find("can.output: q2 does not fit"),
            std::string::npos);
  // The ECU on another address moves the rule with it.
  bc::ReferenceLayout ecu;
  ecu.source = 0xB0;
  EXPECT_THROW(bc::parse_pose_output_toml("", "crane.toml", ecu), std::runtime_error);
  EXPECT_TRUE(pose_output_toml_error("[can.output]\nsource_address = 0x81\n").empty());
}

TEST(AddressClaim, GivenCompetingClaimsThenTheSmallerNameWinsAndOurEchoIsIgnored) {
  const uint64_t ours = 0x2000'FF00'000B'05E5ULL;
  bc::AddressClaim claim(0xB0, ours);
  const bc::CanFrame own = bc::address_claim_frame(0xB0, ours, 0);
  EXPECT_EQ(bc::decode_j1939_id(own.id).pgn, bc::kPgnAddressClaimed);
  EXPECT_EQ(bc::decode_j1939_id(own.id).destination, bc::kGlobalAddress);
  EXPECT_EQ(claim.push(own), bc::AddressClaim::Verdict::kNone);
  EXPECT_EQ(claim.push(bc::address_claim_frame(0xB1, ours - 1, 0)), bc::AddressClaim::Verdict::kNone);
  EXPECT_EQ(claim.push(bc::address_claim_frame(0xB0, ours + 1, 0)), bc::AddressClaim::Verdict::kWeWin);
  EXPECT_FALSE(claim.lost());
  EXPECT_EQ(claim.push(bc::address_claim_frame(0xB0, ours - 1, 0)), bc::AddressClaim::Verdict::kWeLose);
  EXPECT_TRUE(claim.lost());
}
