// Forward kinematics against poses computed by hand from Tables 1 and 2 with
// T = Rx(alpha) Tx(a) Rz(theta) Tz(d).
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "boomsense/crane/kinematics.hpp"

namespace bc = boomsense::crane;
using Eigen::Vector3d;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

void expect_near(const Vector3d& actual, const Vector3d& expected, double tol = 1e-12) {
  EXPECT_NEAR(actual.x(), expected.x(), tol);
  EXPECT_NEAR(actual.y(), expected.y(), tol);
  EXPECT_NEAR(actual.z(), expected.z(), tol);
}

Eigen::Matrix3d rx(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

bc::JointState zero_pose(double q4_m = 2.0) {
  bc::JointState q;
  q.q4_m = q4_m;
  return q;
}
}  // namespace

TEST(DhTransform, GivenOneLinkWhenComposedThenEqualsRxTxRzTz) {
  const bc::DhLink link{0.3, 1.2, 0.7, -0.4, bc::LinkVariable::kNone};
  const Eigen::Isometry3d expected = Eigen::Isometry3d(Eigen::AngleAxisd(0.3, Vector3d::UnitX())) *
                                     Eigen::Translation3d(1.2, 0, 0) * Eigen::AngleAxisd(-0.4, Vector3d::UnitZ()) *
                                     Eigen::Translation3d(0, 0, 0.7);
  const Eigen::Isometry3d t = bc::dh_transform(link, bc::JointState{});
  EXPECT_TRUE(t.matrix().isApprox(expected.matrix(), 1e-14));
}

TEST(Kinematics, GivenZeroPoseWhenTipThenOuterBoomPointsUpFromElbow) {
  // O2 = (-0.09, 0, 1.59), O3 = O2 + 2.99 x2 = (2.90, 0, 1.59); z4 = y3 = up,
  // so tip = O3 - 0.24 x3 + q4 z4 = (2.66, 0, 1.59 + q4), R = Rx(90) Rx(-90) = I.
  const bc::Kinematics k;
  const auto t = k.tip(zero_pose(2.0));
  expect_near(t.translation(), Vector3d(2.66, 0, 3.59));
  EXPECT_TRUE(t.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
}

TEST(Kinematics, GivenSlewQuarterTurnWhenTipThenRotatedAboutBaseZ) {
  const bc::Kinematics k;
  auto q = zero_pose(2.0);
  q.q1_rad = 90 * kDeg;
  expect_near(k.tip(q).translation(), Vector3d(0, 2.66, 3.59));
}

TEST(Kinematics, GivenLiftQuarterTurnWhenTipThenFirstBoomVerticalAndOuterBoomBackwards) {
  // x2 = Rx(90) Rz(90) e_x = up; O3 = (-0.09, 0, 4.58); y3 = -x: tip = O3 - 0.24 up - q4 x.
  const bc::Kinematics k;
  auto q = zero_pose(3.0);
  q.q2_rad = 90 * kDeg;
  expect_near(k.tip(q).translation(), Vector3d(-0.09 - 3.0, 0, 4.34));
}

TEST(Kinematics, GivenTransferMinus90WhenTipThenOuterBoomHorizontalOutwards) {
  // x3 = down, y3 = +x: tip = O3 - 0.24 (down) + q4 (+x) = (2.90 + q4, 0, 1.83).
  const bc::Kinematics k;
  auto q = zero_pose(2.5);
  q.q3_rad = -90 * kDeg;
  expect_near(k.tip(q).translation(), Vector3d(2.90 + 2.5, 0, 1.83));
}

TEST(Kinematics, GivenExtensionChangeWhenTipThenMovesAlongZ4) {
  const bc::Kinematics k;
  auto q = zero_pose(2.0);
  q.q2_rad = 0.3;
  q.q3_rad = -1.9;
  const auto t0 = k.tip(q);
  q.q4_m += 0.5;
  const auto t1 = k.tip(q);
  expect_near(t1.translation() - t0.translation(), 0.5 * t0.linear().col(2));
}

TEST(Kinematics, GivenZeroPoseWhenUnitFramesThenMatchHandComputedTable2) {
  const bc::Kinematics k;
  const auto q = zero_pose(2.0);
  // Unit 4: frame 2, then (-90, 2.30, 0, 0) and (0, 0, -0.10, -90).
  const auto u4 = k.unit_frame(4, q);
  expect_near(u4.translation(), Vector3d(2.21, 0, 1.49));
  EXPECT_TRUE(u4.linear().isApprox(rz(-90 * kDeg), 1e-12));
  // Unit 3: frame 3, then (-90, -0.24, 0.47, -90) and (90, 0, -0.10, 0).
  const auto u3 = k.unit_frame(3, q);
  expect_near(u3.translation(), Vector3d(2.76, 0, 2.06));
  EXPECT_TRUE(u3.linear().isApprox(rz(-90 * kDeg) * rx(90 * kDeg), 1e-12));
  // Unit 2: frame 4 (identity at the tip), then (-90, -0.10, -0.10, -135).
  const auto u2 = k.unit_frame(2, q);
  expect_near(u2.translation(), Vector3d(2.56, -0.10, 3.59));
  EXPECT_TRUE(u2.linear().isApprox(rx(-90 * kDeg) * rz(-135 * kDeg), 1e-12));
  // Unit 6: the base frame at its mounting point.
  EXPECT_TRUE(k.unit_frame(6, q).linear().isApprox(Eigen::Matrix3d::Identity()));
}

TEST(Kinematics, GivenSlewWhenUnit5ThenOnlyItsRotationFollowsQ1) {
  const bc::Kinematics k;
  auto q = zero_pose(2.0);
  q.q1_rad = 0.7;
  q.q2_rad = 0.4;  // unit 5 is on the column: lift must not move it
  const auto u5 = k.unit_frame(5, q);
  expect_near(u5.translation(), Vector3d(0, 0, 1.48));
  EXPECT_TRUE(u5.linear().isApprox(rz(0.7 - 90 * kDeg) * rx(-87.5297 * kDeg), 1e-12));
}

TEST(Kinematics, GivenTransferChangeWhenUnit4ThenUnit4DoesNotMove) {
  const bc::Kinematics k;
  auto q = zero_pose(2.0);
  q.q2_rad = 0.2;
  const auto before = k.unit_frame(4, q);
  q.q3_rad = -1.2;
  const auto after = k.unit_frame(4, q);
  EXPECT_TRUE(before.matrix().isApprox(after.matrix(), 1e-14));
  EXPECT_FALSE(k.unit_frame(3, q).matrix().isApprox(k.unit_frame(3, zero_pose()).matrix(), 1e-3));
}

TEST(Kinematics, GivenToolSwayWhenUnit1ThenHangsBelowPivotAlongTiltedPole) {
  const bc::Kinematics k;
  auto q = zero_pose(2.0);
  expect_near(k.unit_frame(1, q).translation(), Vector3d(2.66, 0, 3.59 - 0.8));
  q.sway_y_rad = 0.1;  // + sway_y moves unit 1 to -x
  expect_near(k.unit_frame(1, q).translation(), Vector3d(2.66 - 0.8 * std::sin(0.1), 0, 3.59 - 0.8 * std::cos(0.1)));
  q.sway_y_rad = 0;
  q.sway_x_rad = 0.1;  // + sway_x moves unit 1 to +y
  expect_near(k.unit_frame(1, q).translation(), Vector3d(2.66, 0.8 * std::sin(0.1), 3.59 - 0.8 * std::cos(0.1)));
  q.q5_rad = 0.5;  // rotator turns the frame about the pole, not its position
  const auto u1 = k.unit_frame(1, q);
  expect_near(u1.linear().col(2), rx(0.1) * Vector3d::UnitZ());
}

TEST(Kinematics, GivenZeroPoseWhenUnitArcsThenMeasuredAlongCentreLineThroughJoints) {
  // Centre line: unit 1 -0.8- tip -2.0- elbow offset -0.24- O3 -2.99- O2 -0.09- O1 -1.59- O0.
  const bc::Kinematics k;
  const auto q = zero_pose(2.0);
  EXPECT_NEAR(k.unit_arc_m(1, q), 0.0, 1e-12);
  EXPECT_NEAR(k.unit_arc_m(2, q), 0.8, 1e-12);
  EXPECT_NEAR(k.unit_arc_m(3, q), 0.8 + (3.59 - 2.06), 1e-12);
  EXPECT_NEAR(k.unit_arc_m(4, q), 0.8 + 2.0 + 0.24 + (2.90 - 2.21), 1e-12);
  EXPECT_NEAR(k.unit_arc_m(5, q), 0.8 + 2.0 + 0.24 + 2.99 + 0.09 + (1.59 - 1.48), 1e-12);
  // Unit 6 at the foot of the slew column (INTERFACES section 4): span 5 is
  // the column below unit 5.
  const double s6 = 0.8 + 2.0 + 0.24 + 2.99 + 0.09 + 1.59;
  EXPECT_NEAR(k.unit_arc_m(6, q), s6, 1e-12);
  EXPECT_NEAR(k.unit_arc_m(6, q) - k.unit_arc_m(5, q), 1.48, 1e-12);
  EXPECT_NEAR(k.span_arc_m(3, 0.5, q), 0.5 * (k.unit_arc_m(3, q) + k.unit_arc_m(4, q)), 1e-12);
  expect_near(k.point_at_arc(0.8 + 1.0, q), Vector3d(2.66, 0, 2.59));
}

TEST(Kinematics, GivenBadUnitOrSpanWhenAskedThenThrowsNamingIt) {
  const bc::Kinematics k;
  EXPECT_THROW(k.unit_frame(7, zero_pose()), std::out_of_range);
  EXPECT_THROW(k.unit_frame(0, zero_pose()), std::out_of_range);
  EXPECT_THROW(k.span_arc_m(6, 0.5, zero_pose()), std::out_of_range);
}
