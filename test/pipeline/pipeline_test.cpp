// Pipeline, constructed directly and fed rows of a crane that moves exactly
// as the kinematics says (test/support/synthetic_crane.hpp: gravity and the
// slew's acceleration in each unit's frame, no noise, no bias).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "boomsense/pipeline/pipeline.hpp"
#include "synthetic_calibration.hpp"

namespace bp = boomsense::pipeline;
namespace bpose = boomsense::pose;
using boomsense::crane::JointState;
using boomsense::protocol::RecordingRow;
using boomsense::testing::SyntheticCrane;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

using boomsense::testing::calibrate;
using boomsense::testing::pose_deg;

struct Collected {
  std::vector<bp::AngleOutput> angles;
};

Collected run(bp::Pipeline& pipe, const std::vector<RecordingRow>& rows) {
  Collected c;
  pipe.on_angles = [&](const bp::AngleOutput& o) { c.angles.push_back(o); };
  for (const auto& r : rows) pipe.push(r);
  pipe.finish();
  return c;
}

}  // namespace

TEST(Pipeline, GivenACalibratedCraneWhenItHoldsAPoseNotSeenInCalibrationThenTheAnglesAreThatPose) {
  const SyntheticCrane crane;
  const bpose::PoseCalibration cal = calibrate(crane);
  bp::Pipeline pipe(crane.config, {}, cal, std::nullopt);
  const JointState truth = pose_deg(22, -45);
  const Collected c = run(pipe, crane.rows(3.0, [&](double) { return truth; }));
  ASSERT_GT(c.angles.size(), 250u);
  const auto& last = c.angles.back();
  EXPECT_NEAR(last.q2_rad / kDeg, 22.0, 0.05);
  EXPECT_NEAR(last.q3_rad / kDeg, -45.0, 0.05);
  EXPECT_TRUE(last.still);
  EXPECT_EQ(pipe.stats().angles, c.angles.size());
  EXPECT_NEAR(pipe.current_pose().q2_rad / kDeg, 22.0, 0.05);
}

TEST(Pipeline, GivenAConstantSlewThenTheSlewRateAndTheIntegratedQ1FollowIt) {
  const SyntheticCrane crane;
  bp::Pipeline pipe(crane.config, {}, std::nullopt, std::nullopt);
  const double rate_degps = 15.0;
  const Collected c = run(pipe, crane.rows(4.0, [&](double t) { return pose_deg(20, -40, rate_degps * t); }));
  ASSERT_FALSE(c.angles.empty());
  const auto& last = c.angles.back();
  EXPECT_NEAR(last.q1_rate_radps / kDeg, rate_degps, 0.3);
  const double t = last.t_s - static_cast<double>(crane.epoch_us) * 1e-6;
  EXPECT_NEAR(last.q1_rad / kDeg, rate_degps * t, 1.0);
  EXPECT_FALSE(last.still) << "slewing at 15 deg/s is not still";
}

TEST(Pipeline, GivenDuplicatedReorderedAndForeignRowsThenTheyAreCountedAndNotFiltered) {
  const SyntheticCrane crane;
  bp::Pipeline pipe(crane.config, {}, std::nullopt, std::nullopt);
  auto rows = crane.rows(0.5, [](double) { return pose_deg(10, -30); });
  rows.push_back(rows[100]);  // a frame received twice, late
  rows.push_back(rows[0]);    // and an old one
  RecordingRow foreign = rows[1];
  foreign.frame.serial = 42;
  rows.push_back(foreign);
  run(pipe, rows);
  EXPECT_EQ(pipe.stats().rows, rows.size());
  EXPECT_EQ(pipe.stats().unknown_serial, 1u);
  EXPECT_EQ(pipe.stats().duplicates + pipe.stats().out_of_order, 2u);
  EXPECT_EQ(pipe.unit(3).frames, 500u);
}

TEST(Pipeline, GivenAStalledLinkThatBurstsAndDropsFramesAtTheSourceThenItIsNoRestartAndAnglesGoOn) {
  const SyntheticCrane crane;
  const bpose::PoseCalibration cal = calibrate(crane);
  bp::Pipeline pipe(crane.config, {}, cal, std::nullopt);
  const auto all = crane.rows(5.0, [](double) { return pose_deg(15, -35); });
  // Unit 3's server starved for 1.5 s: what the pty held arrives in a burst
  // at 3.5 s, what did not fit (the 0.8 s after it filled) is lost.
  const uint32_t serial3 = crane.config.serial_by_unit.at(3);
  const int64_t stall_us = crane.epoch_us + 2'000'000, burst_us = crane.epoch_us + 3'500'000;
  std::vector<RecordingRow> rows;
  for (RecordingRow r : all) {
    if (r.frame.serial == serial3 && r.recv_time_us >= stall_us && r.recv_time_us < burst_us) {
      if (r.recv_time_us >= stall_us + 700'000) continue;  // dropped by the full pty
      r.recv_time_us = burst_us;                          // held, then read at once
    }
    rows.push_back(r);
  }
  std::stable_sort(rows.begin(), rows.end(),
                   [](const RecordingRow& a, const RecordingRow& b) { return a.recv_time_us < b.recv_time_us; });
  const Collected c = run(pipe, rows);
  EXPECT_EQ(pipe.stats().counter_restarts, 0u);
  ASSERT_FALSE(c.angles.empty());
  const auto& last = c.angles.back();
  EXPECT_GT(last.t_s - static_cast<double>(crane.epoch_us) * 1e-6, 4.5) << "angles stopped after the stall";
  EXPECT_NEAR(last.q2_rad / kDeg, 15.0, 0.1);
}

TEST(Pipeline, GivenAUnitPowerCycledWhenItsCounterRestartsThenItIsCountedOnceAndNoFrameIsDropped) {
  const SyntheticCrane crane;
  const bpose::PoseCalibration cal = calibrate(crane);
  bp::Pipeline pipe(crane.config, {}, cal, std::nullopt);
  auto rows = crane.rows(4.0, [](double) { return pose_deg(15, -35); });
  // Unit 3 boots again 2 s in: its counter starts over at 1 ms.
  const uint32_t serial3 = crane.config.serial_by_unit.at(3);
  const int64_t restart_recv_us = crane.epoch_us + 2'000'000;
  std::optional<uint32_t> offset_us;
  uint64_t unit3_rows = 0;
  for (auto& r : rows) {
    if (r.frame.serial != serial3) continue;
    ++unit3_rows;
    if (r.recv_time_us < restart_recv_us) continue;
    if (!offset_us) offset_us = r.frame.device_us - 1000;
    r.frame.device_us -= *offset_us;
  }
  ASSERT_TRUE(offset_us.has_value());
  const Collected c = run(pipe, rows);
  EXPECT_EQ(pipe.stats().counter_restarts, 1u);
  EXPECT_EQ(pipe.unit(3).counter_restarts, 1u);
  EXPECT_EQ(pipe.unit(2).counter_restarts, 0u);
  EXPECT_EQ(pipe.stats().out_of_order, 0u);
  EXPECT_EQ(pipe.unit(3).frames, unit3_rows) << "frames after the restart dropped";
  ASSERT_FALSE(c.angles.empty());
  const auto& last = c.angles.back();
  EXPECT_GT(last.t_s - static_cast<double>(crane.epoch_us) * 1e-6, 3.5) << "angles stopped at the restart";
  EXPECT_NEAR(last.q2_rad / kDeg, 15.0, 0.1);
  EXPECT_NEAR(last.q3_rad / kDeg, -35.0, 0.1);
}

TEST(Pipeline, GivenUnitsOnASlowerPathWhenTheirRowsArriveLateThenTheGridWaitsForThemAndStaysInOrder) {
  SyntheticCrane crane;
  const bpose::PoseCalibration cal = calibrate(crane);
  auto rows = crane.rows(3.0, [](double) { return pose_deg(15, -50); });
  // GIVEN units 3 and 4 behind a network 80 ms slower
  for (auto& r : rows)
    if (r.frame.serial == crane.config.serial_by_unit.at(3) || r.frame.serial == crane.config.serial_by_unit.at(4))
      r.recv_time_us += 80'000;
  std::stable_sort(rows.begin(), rows.end(),
                   [](const auto& a, const auto& b) { return a.recv_time_us < b.recv_time_us; });
  bp::Pipeline pipe(crane.config, {}, cal, std::nullopt);
  const Collected c = run(pipe, rows);
  ASSERT_GT(c.angles.size(), 200u);
  for (size_t i = 1; i < c.angles.size(); ++i) ASSERT_GT(c.angles[i].t_s, c.angles[i - 1].t_s);
  // THEN every grid point after the late units' first frames has angles
  // (before them the grid runs on the units that stream; none is extrapolated)
  // (and the filters' start from their first filter_start_s of samples)
  const double first_late_s =
      static_cast<double>(crane.epoch_us + crane.delay_us + 80'000) * 1e-6 + bp::PipelineParams{}.filter_start_s;
  for (const auto& o : c.angles)
    if (o.t_s > first_late_s) {
      ASSERT_FALSE(std::isnan(o.q2_rad)) << o.t_s - first_late_s;
    }
}

TEST(Pipeline, GivenARequiredUnitThatNeverStreamsThenGridPointsHaveNoAngles) {
  const SyntheticCrane crane;
  const bpose::PoseCalibration cal = calibrate(crane);
  auto rows = crane.rows(1.0, [](double) { return pose_deg(15, -50); });
  std::erase_if(rows, [&](const RecordingRow& r) { return r.frame.serial == crane.config.serial_by_unit.at(4); });
  bp::Pipeline pipe(crane.config, {}, cal, std::nullopt);
  const Collected c = run(pipe, rows);
  ASSERT_FALSE(c.angles.empty());
  EXPECT_TRUE(std::all_of(c.angles.begin(), c.angles.end(), [](const auto& o) { return std::isnan(o.q2_rad); }));
}

TEST(Pipeline, GivenAReferenceWithoutPoseCalibrationThenItsJointsDriveTheCurrentPose) {
  const SyntheticCrane crane;
  bp::Pipeline pipe(crane.config, {}, std::nullopt, std::nullopt);
  boomsense::crane::JointReference r;
  r.t_s = 1.0;
  r.q = pose_deg(12, -34);
  r.q.q4_m = 3.3;
  pipe.push_reference(r);
  EXPECT_DOUBLE_EQ(pipe.current_pose().q4_m, 3.3);
  EXPECT_DOUBLE_EQ(pipe.current_pose().q2_rad, r.q.q2_rad);
  EXPECT_DOUBLE_EQ(pipe.current_pose().q3_rad, r.q.q3_rad);
}

