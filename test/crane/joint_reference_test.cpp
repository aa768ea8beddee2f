// The one joint-reference rule (crane/joint_reference.hpp): linear between
// neighbours, valid only inside [first, last], no reference across a gap.
#include <gtest/gtest.h>

#include "boomsense/crane/joint_reference.hpp"

namespace bc = boomsense::crane;

namespace {
bc::JointReference at_q2(double t_s, double q2_rad) {
  bc::JointReference r;
  r.t_s = t_s;
  r.q.q2_rad = q2_rad;
  return r;
}
}  // namespace

TEST(JointReferenceSeries, GivenUnsortedSamplesWhenAskedInsideThenInterpolatesLinearly) {
  const bc::JointReferenceSeries s({at_q2(1.01, 1.0), at_q2(1.0, 0.0), at_q2(2.0, 0.0)}, 0.1);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_DOUBLE_EQ(s.first_s(), 1.0);
  EXPECT_DOUBLE_EQ(s.last_s(), 2.0);
  const auto q = s.at(1.005);
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(q->q2_rad, 0.5, 1e-9);
}

TEST(JointReferenceSeries, GivenAGapLongerThanTheLimitWhenAskedInsideItThenNoReference) {
  const bc::JointReferenceSeries s({at_q2(1.0, 0.0), at_q2(1.01, 1.0), at_q2(2.0, 0.0)}, 0.1);
  EXPECT_FALSE(s.at(1.5).has_value()) << "gap of 0.99 s > 0.1 s";
  // THEN the samples at both ends of the gap are still references themselves
  EXPECT_NEAR(s.at(1.01)->q2_rad, 1.0, 1e-12);
  EXPECT_NEAR(s.at(2.0)->q2_rad, 0.0, 1e-12);
}

TEST(JointReferenceSeries, GivenTimesOutsideFirstToLastThenNoReferenceAndBothEndsIncluded) {
  const bc::JointReferenceSeries s({at_q2(1.0, 0.25), at_q2(1.05, 0.5)});
  EXPECT_FALSE(s.at(0.999999).has_value());
  EXPECT_FALSE(s.at(1.050001).has_value());
  EXPECT_DOUBLE_EQ(s.at(1.0)->q2_rad, 0.25);
  EXPECT_DOUBLE_EQ(s.at(1.05)->q2_rad, 0.5);
  EXPECT_FALSE(bc::JointReferenceSeries().at(1.0).has_value());
}

TEST(JointReferenceSeries, GivenTwoSamplesAtOneInstantThenTheFirstIsKept) {
  const bc::JointReferenceSeries s({at_q2(1.0, 0.1), at_q2(1.0, 0.9), at_q2(1.02, 0.3)});
  EXPECT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s.at(1.0)->q2_rad, 0.1);
}

TEST(JointReferenceSeries, GivenJointsTheEcuDoesNotSendThenTheyComeFromTheEarlierSample) {
  bc::JointReference a, b;
  a.t_s = 0.0;
  b.t_s = 0.02;
  a.q.q1_rad = 0.0, b.q.q1_rad = 0.2;
  a.q.q3_rad = -1.0, b.q.q3_rad = -1.2;
  a.q.q4_m = 3.0, b.q.q4_m = 3.2;
  a.q.q5_rad = 0.7, b.q.q5_rad = -0.7;
  const auto q = bc::JointReferenceSeries({a, b}).at(0.005);
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(q->q1_rad, 0.05, 1e-12);
  EXPECT_NEAR(q->q3_rad, -1.05, 1e-12);
  EXPECT_NEAR(q->q4_m, 3.05, 1e-12);
  EXPECT_DOUBLE_EQ(q->q5_rad, 0.7);
}
