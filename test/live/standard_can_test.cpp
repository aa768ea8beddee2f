// The standard J1939 messages of the live CAN output (issue 27): claims of
// every address first, then the proprietary pose and each sensor's SSI2,
// ARI and ACCS every period; Request for Address Claimed answered at once by
// the addresses it names; a Request for what an address does not send
// refused with a NACK; the sensors' axes and readings from a unit's motion.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "boomsense/can/j1939.hpp"
#include "boomsense/can/pose_output.hpp"
#include "boomsense/can/standard_output.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/live/pose_can_output.hpp"
#include "boomsense/live/segment_sensors.hpp"
#include "recording_can_sink.hpp"

namespace bl = boomsense::live;
namespace bc = boomsense::can;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int64_t kT0_us = 1'700'000'000'000'000;

using boomsense::testing::RecordingCanSink;

bl::PoseEstimate estimate_at(double t_s) {
  bl::PoseEstimate v;
  v.valid = true;
  v.t_s = t_s;
  v.q.q2_rad = 20 * kDeg;
  v.q.q3_rad = -100 * kDeg;
  v.q.q4_m = 3;
  return v;
}

bc::PoseOutputConfig both() {
  return bc::parse_pose_output_toml("[can.output]\nmessages = [\"proprietary\", \"standard\"]\n", "crane.toml",
                                    bc::ReferenceLayout{});
}

bl::SensorReader fresh_readings(size_t n) {
  return [n](double) {
    std::vector<bl::SensorReadings> r(n);
    for (auto& x : r) {
      x.unit_fresh = true;
      x.slope.pitch_deg = 10;
      x.slope.pitch_fom = bc::FigureOfMerit::kFullyFunctional;
    }
    return r;
  };
}

std::map<uint32_t, int> count_by_pgn_and_source(const std::vector<bc::CanFrame>& frames) {
  std::map<uint32_t, int> n;
  for (const auto& f : frames) {
    const auto id = bc::decode_j1939_id(f.id);
    ++n[(id.pgn << 8) | id.source];
  }
  return n;
}

}  // namespace

TEST(StandardCan, GivenBothMessagesThenEveryAddressClaimsFirstThenPoseAndNineStandardFramesEachPeriod) {
  std::vector<bc::CanFrame> sent, bus;
  const bc::PoseOutputConfig cfg = both();
  bl::PoseCanOutput out(cfg, 100.0, std::make_unique<RecordingCanSink>(&sent, &bus), 0.2, fresh_readings(3));
  for (int i = 0; i < 100; ++i) out.tick(kT0_us + i * 10'000, estimate_at(1'700'000'000.0 + i * 0.01));
  ASSERT_GE(sent.size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(bc::decode_j1939_id(sent[i].id).pgn, bc::kPgnAddressClaimed);
  const auto n = count_by_pgn_and_source(sent);
  EXPECT_EQ(n.at((bc::kPgnAddressClaimed << 8) | 0xB0), 1);
  EXPECT_EQ(n.at((bc::kPgnAddressClaimed << 8) | 0xB3), 1);
  EXPECT_EQ(n.at((0xFF11u << 8) | 0xB0), 100);
  for (const uint32_t sa : {0xB1u, 0xB2u, 0xB3u})
    for (const uint32_t pgn : {bc::kPgnSlopeSensor2, bc::kPgnAngularRate, bc::kPgnAcceleration})
      EXPECT_EQ(n.at((pgn << 8) | sa), 100) << std::hex << pgn << " from " << sa;
  EXPECT_EQ(out.stats().standard_sent, 900u);
  // Each claim is of its own NAME.
  EXPECT_NE(sent[1].data, sent[2].data);
}

TEST(StandardCan, GivenARequestForAddressClaimedThenTheAddressesItNamesClaimAtOnce) {
  std::vector<bc::CanFrame> sent, bus;
  bl::PoseCanOutput out(both(), 100.0, std::make_unique<RecordingCanSink>(&sent, &bus), 0.2, fresh_readings(3));
  out.tick(kT0_us, estimate_at(1'700'000'000.0));
  sent.clear();
  // To everyone: the four addresses claim, within the same turn, before the period is due.
  bus.push_back(bc::request_frame(bc::kPgnAddressClaimed, 0x27, 0xFF, kT0_us + 1000));
  out.tick(kT0_us + 1000, estimate_at(1'700'000'000.0));
  ASSERT_EQ(sent.size(), 4u);
  std::vector<uint8_t> sources;
  for (const auto& f : sent) {
    EXPECT_EQ(bc::decode_j1939_id(f.id).pgn, bc::kPgnAddressClaimed);
    EXPECT_EQ(bc::decode_j1939_id(f.id).destination, 0xFF);
    sources.push_back(bc::decode_j1939_id(f.id).source);
  }
  EXPECT_EQ(sources, (std::vector<uint8_t>{0xB0, 0xB1, 0xB2, 0xB3}));
  // To one sensor: that one alone; to another node: nobody.
  sent.clear();
  bus.push_back(bc::request_frame(bc::kPgnAddressClaimed, 0x27, 0xB2, kT0_us + 2000));
  bus.push_back(bc::request_frame(bc::kPgnAddressClaimed, 0x27, 0x80, kT0_us + 2000));
  out.tick(kT0_us + 2000, estimate_at(1'700'000'000.0));
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(bc::decode_j1939_id(sent[0].id).source, 0xB2);
  EXPECT_EQ(out.stats().requests_answered, 5u);
  // A request to a sensor for a PGN it does not send: a NACK naming it and the requester.
  sent.clear();
  bus.push_back(bc::request_frame(0xFEF1, 0x27, 0xB1, kT0_us + 3000));
  bus.push_back(bc::request_frame(bc::kPgnSlopeSensor2, 0x27, 0xB1, kT0_us + 3000));  // it sends this: no NACK
  out.tick(kT0_us + 3000, estimate_at(1'700'000'000.0));
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(bc::decode_j1939_id(sent[0].id).pgn, bc::kPgnAcknowledgement);
  EXPECT_EQ(sent[0].data[0], 1);
  EXPECT_EQ(sent[0].data[4], 0x27);
  EXPECT_EQ(out.stats().nacks, 1u);
}

TEST(StandardCan, GivenTheProprietaryMessageAloneThenARequestIsAnsweredToo) {
  std::vector<bc::CanFrame> sent, bus;
  bl::PoseCanOutput out(bc::default_pose_output(), 100.0, std::make_unique<RecordingCanSink>(&sent, &bus));
  out.tick(kT0_us, estimate_at(1'700'000'000.0));
  sent.clear();
  bus.push_back(bc::request_frame(bc::kPgnAddressClaimed, 0x27, 0xB0, kT0_us + 1000));
  out.tick(kT0_us + 1000, estimate_at(1'700'000'000.0));
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].id, 0x18EEFFB0u);
}

TEST(StandardCan, GivenALostSensorAddressThenOnlyThatSensorFallsSilent) {
  std::vector<bc::CanFrame> sent, bus;
  const bc::PoseOutputConfig cfg = both();
  bl::PoseCanOutput out(cfg, 100.0, std::make_unique<RecordingCanSink>(&sent, &bus), 0.2, fresh_readings(3));
  out.tick(kT0_us, estimate_at(1'700'000'000.0));
  bus.push_back(bc::address_claim_frame(0xB2, cfg.sensors[1].name - 1, kT0_us));
  sent.clear();
  for (int i = 1; i <= 10; ++i) out.tick(kT0_us + i * 10'000, estimate_at(1'700'000'000.0 + i * 0.01));
  const auto n = count_by_pgn_and_source(sent);
  EXPECT_EQ(n.count((bc::kPgnSlopeSensor2 << 8) | 0xB2), 0u);
  EXPECT_EQ(n.at((bc::kPgnSlopeSensor2 << 8) | 0xB1), 10);
  EXPECT_EQ(n.at((0xFF11u << 8) | 0xB0), 10);
  EXPECT_EQ(out.stats().sensors_silenced, 1u);
  EXPECT_FALSE(out.stats().silenced);
}

TEST(SegmentSensors, GivenTheDhChainThenEachSegmentsAxesAreOrthonormalAndForwardIsTheSegment) {
  const boomsense::crane::Kinematics k;
  for (const int unit : {2, 3, 4}) {
    const bl::SegmentAxes ax = bl::segment_axes(k, unit);
    EXPECT_NEAR(ax.forward.norm(), 1, 1e-12);
    EXPECT_NEAR(ax.forward.dot(ax.right), 0, 1e-12);
    EXPECT_NEAR(ax.up.dot(ax.forward), 0, 1e-12);
    // At another joint state the forward axis, in the base frame, is along the segment.
    boomsense::crane::JointState q;
    q.q1_rad = 0.4;
    q.q2_rad = 0.5;
    q.q3_rad = -1.9;
    q.q4_m = 3.1;
    const Eigen::Matrix3d r = k.unit_frame(unit, q).linear();
    const Eigen::Vector3d fwd = r * ax.forward;
    const double pitch = std::asin(fwd.z());
    const double expected = unit == 4 ? q.q2_rad : q.q2_rad + q.q3_rad + 90 * kDeg;
    EXPECT_NEAR(pitch, expected, 1e-9) << "unit " << unit;
    // Right is horizontal and to the right looking forward (slew 0.4 rad).
    const Eigen::Vector3d right = r * ax.right;
    EXPECT_NEAR(right.z(), 0, 1e-9);
    EXPECT_GT(right.dot(fwd.cross(Eigen::Vector3d::UnitZ())), 0);
  }
  EXPECT_THROW(bl::segment_axes(k, 5), std::out_of_range);
}

TEST(SegmentSensors, GivenAUnitTiltedAboutItsSegmentAndTurningThenRollRatesAndAccelerationsFollow) {
  const boomsense::crane::Kinematics k;
  std::vector<bc::SlopeSensorConfig> cfg{{4, 0xB1, 1, 3}, {3, 0xB2, 2, 3}};
  const bl::SegmentSensors sensors(k, cfg);
  boomsense::crane::JointState q;
  q.q2_rad = 0.35;
  q.q3_rad = -1.6;
  std::array<bl::UnitMotion, 7> motion{};
  const double roll = 3.0 * kDeg;  // the chassis on a side slope: right side down
  for (const auto& c : cfg) {
    const bl::SegmentAxes ax = bl::segment_axes(k, c.unit);
    // Gravity's up in the base frame of a crane rolled right side down
    // about the segment's forward axis: up seen in the unit frame.
    const Eigen::Matrix3d r_bu = k.unit_frame(c.unit, q).linear();
    const Eigen::Vector3d fwd_base = r_bu * ax.forward;
    const Eigen::Vector3d up_world_in_base = Eigen::AngleAxisd(-roll, fwd_base) * Eigen::Vector3d::UnitZ();
    bl::UnitMotion& m = motion[static_cast<size_t>(c.unit)];
    m.valid = true;
    m.t_s = 100.0;
    m.up = r_bu.transpose() * up_world_in_base;
    m.gyro_radps = 0.2 * ax.right + 0.05 * ax.forward - 0.1 * ax.up;
    m.accel_mps2 = 9.81 * m.up;
    m.samples = 10;
  }
  bl::PoseEstimate e;
  e.valid = true;
  e.t_s = 99.99;
  e.q = q;
  e.quality.q3 = bl::JointQuality::kExtrapolated;
  const auto r = sensors.read(100.005, e, motion);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_NEAR(*r[0].slope.pitch_deg, q.q2_rad / kDeg, 1e-9);
  EXPECT_NEAR(*r[1].slope.pitch_deg, (q.q2_rad + q.q3_rad) / kDeg + 90, 1e-9);
  EXPECT_EQ(r[0].slope.pitch_fom, bc::FigureOfMerit::kFullyFunctional);
  EXPECT_EQ(r[1].slope.pitch_fom, bc::FigureOfMerit::kDegraded);  // q3 outside the envelope
  EXPECT_NEAR(r[0].slope.latency_s, 0.015, 1e-9);
  for (const auto& x : r) {
    EXPECT_TRUE(x.unit_fresh);
    EXPECT_NEAR(*x.slope.roll_deg, 3.0, 1e-6);
    EXPECT_NEAR(*x.rate.pitch_degps, 0.2 / kDeg, 1e-9);
    EXPECT_NEAR(*x.rate.roll_degps, 0.05 / kDeg, 1e-9);
    EXPECT_NEAR(*x.rate.yaw_degps, 0.1 / kDeg, 1e-9);
    const double g = std::hypot(*x.accel.lateral_mps2, *x.accel.longitudinal_mps2, *x.accel.vertical_mps2);
    EXPECT_NEAR(g, 9.81, 1e-9);
    EXPECT_LT(*x.accel.lateral_mps2, 0);  // right side down: gravity's up leans left
  }
  // A unit silent for longer than the age limit: not fresh (its sensor stops).
  const auto later = sensors.read(100.5, e, motion);
  EXPECT_FALSE(later[0].unit_fresh);
  EXPECT_FALSE(later[0].slope.pitch_deg.has_value());  // the estimate is old too
  // q2 stale (unit 4 or 5 silent): both pitches lose their merit, roll keeps its own.
  e.quality.q2 = bl::JointQuality::kStale;
  e.quality.q3 = bl::JointQuality::kOk;
  const auto stale = sensors.read(100.005, e, motion);
  EXPECT_NE(stale[0].slope.pitch_fom, bc::FigureOfMerit::kFullyFunctional);
  EXPECT_NE(stale[1].slope.pitch_fom, bc::FigureOfMerit::kFullyFunctional);
  EXPECT_EQ(stale[0].slope.roll_fom, bc::FigureOfMerit::kFullyFunctional);
}
