#include "boomsense/pose/joint_angles.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace bp = boomsense::pose;
namespace bc = boomsense::crane;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

// What a perfectly still unit would read as up, with the chassis tilted by R_lean.
Eigen::Vector3d up_of(const bc::Kinematics& k, int unit, const bc::JointState& q,
                      const Eigen::Matrix3d& r_world_base = Eigen::Matrix3d::Identity()) {
  const Eigen::Matrix3d r_world_unit = r_world_base * k.unit_frame(unit, q).linear();
  return r_world_unit.transpose() * Eigen::Vector3d::UnitZ();
}

bp::PoseSample sample_at(const bc::Kinematics& k, const bc::JointState& q, const Eigen::Matrix3d& lean) {
  bp::PoseSample s;
  for (int u = 2; u <= 5; ++u) {
    s.gamma_rad[static_cast<size_t>(u)] = bp::gravity_angle(bp::plane_axes(k, u), up_of(k, u, q, lean));
    s.valid[static_cast<size_t>(u)] = true;
  }
  s.q2_ref_rad = q.q2_rad;
  s.q3_ref_rad = q.q3_rad;
  s.still = true;
  return s;
}

// The lift and fold joints at these angles, the others at zero.
bc::JointState boom_at(double q2_deg, double q3_deg) {
  bc::JointState q;
  q.q2_rad = q2_deg * kDeg;
  q.q3_rad = q3_deg * kDeg;
  return q;
}

bc::JointState random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  bc::JointState q;
  q.q1_rad = u(rng) * 3.0;
  q.q2_rad = (20 + 30 * u(rng)) * kDeg;
  q.q3_rad = (-60 + 40 * u(rng)) * kDeg;
  q.q4_m = 2.0 + 0.8 * u(rng);
  return q;
}
}  // namespace

TEST(PlaneAxes, TheJointAxisIsFixedInEachUnitFrameWhateverThePose) {
  const bc::Kinematics k;
  std::mt19937 rng(1);
  for (int unit = 2; unit <= 5; ++unit) {
    const bp::PlaneAxes axes = bp::plane_axes(k, unit);
    EXPECT_NEAR(axes.axis.norm(), 1.0, 1e-12);
    EXPECT_NEAR(axes.e1.dot(axes.axis), 0.0, 1e-12);
    EXPECT_NEAR(axes.e2.dot(axes.axis), 0.0, 1e-12);
    for (int i = 0; i < 20; ++i) {
      const bc::JointState q = random_state(rng);
      Eigen::Isometry3d t2 = Eigen::Isometry3d::Identity();
      for (int l = 0; l < 2; ++l) t2 = t2 * bc::dh_transform(k.geometry().tip_links[static_cast<size_t>(l)], q);
      const Eigen::Vector3d axis_unit = k.unit_frame(unit, q).linear().transpose() * t2.linear().col(2);
      EXPECT_LT((axis_unit - axes.axis).norm(), 1e-9) << "unit " << unit;
    }
  }
  EXPECT_THROW(bp::plane_axes(k, 1), std::out_of_range);
  EXPECT_THROW(bp::plane_axes(k, 6), std::out_of_range);
}

TEST(JointAngles, GivenExactGravityDirectionsThenEquations8And9RecoverTheJoints) {
  const bc::Kinematics k;
  std::mt19937 rng(2);
  std::vector<bp::PoseSample> drive;
  for (int i = 0; i < 50; ++i) drive.push_back(sample_at(k, random_state(rng), Eigen::Matrix3d::Identity()));
  const bp::PoseCalibration cal = bp::fit_pose_calibration(drive, bp::PoseFitMethod::kDesignDocument);
  for (int i = 0; i < 50; ++i) {
    const bc::JointState q = random_state(rng);
    // The tractor leans in the boom plane: unit 5 cancels it (eq. 8).
    Eigen::Isometry3d t2 = Eigen::Isometry3d::Identity();
    for (int l = 0; l < 2; ++l) t2 = t2 * bc::dh_transform(k.geometry().tip_links[static_cast<size_t>(l)], q);
    const Eigen::Matrix3d lean(Eigen::AngleAxisd(3.0 * kDeg, t2.linear().col(2)));
    const bp::PoseSample s = sample_at(k, q, lean);
    const bp::JointAngles est = bp::estimate_joint_angles(cal, s.gamma_rad[3], s.gamma_rad[4], s.gamma_rad[5]);
    EXPECT_NEAR(est.q2_rad, q.q2_rad, 1e-9);
    EXPECT_NEAR(est.q3_rad, q.q3_rad, 1e-9);
  }
}

TEST(JointAngles, RobustFitIgnoresTransientsThatBiasTheDesignDocumentMean) {
  const bc::Kinematics k;
  std::mt19937 rng(3);
  std::vector<bp::PoseSample> drive;
  for (int i = 0; i < 200; ++i) {
    bp::PoseSample s = sample_at(k, random_state(rng), Eigen::Matrix3d::Identity());
    if (i % 4 == 0) {  // a quarter of the drive in motion: unit 4 reads 4 deg off
      s.gamma_rad[4] += 4.0 * kDeg;
      s.still = false;
    }
    drive.push_back(s);
  }
  const bp::PoseSample clean = sample_at(k, bc::JointState{}, Eigen::Matrix3d::Identity());
  const double truth_beta2 = clean.gamma_rad[4] - clean.gamma_rad[5];
  const auto dd = bp::fit_pose_calibration(drive, bp::PoseFitMethod::kDesignDocument);
  const auto robust = bp::fit_pose_calibration(drive, bp::PoseFitMethod::kRobust);
  EXPECT_NEAR(bp::wrap_angle(dd.beta2_rad - truth_beta2), 1.0 * kDeg, 1e-6);  // mean biased by 4/4
  EXPECT_NEAR(bp::wrap_angle(robust.beta2_rad - truth_beta2), 0.0, 1e-9);
  ASSERT_TRUE(robust.beta3_unit2_rad.has_value());
}

TEST(JointAngles, UnitTwoFusedWithUnitThreeGivesTheSameTransferAngle) {
  const bc::Kinematics k;
  std::mt19937 rng(4);
  std::vector<bp::PoseSample> drive;
  for (int i = 0; i < 30; ++i) drive.push_back(sample_at(k, random_state(rng), Eigen::Matrix3d::Identity()));
  const auto cal = bp::fit_pose_calibration(drive, bp::PoseFitMethod::kRobust);
  const bc::JointState q = random_state(rng);
  const bp::PoseSample s = sample_at(k, q, Eigen::Matrix3d::Identity());
  const auto est = bp::estimate_joint_angles(cal, s.gamma_rad[3], s.gamma_rad[4], s.gamma_rad[5], s.gamma_rad[2]);
  EXPECT_NEAR(est.q3_rad, q.q3_rad, 1e-9);
}

TEST(JointAngles, AReferenceThatNeverMovesIsAnError) {
  const bc::Kinematics k;
  std::vector<bp::PoseSample> drive(20, sample_at(k, bc::JointState{}, Eigen::Matrix3d::Identity()));
  EXPECT_THROW(bp::fit_pose_calibration(drive, bp::PoseFitMethod::kRobust), std::runtime_error);
  std::vector<bp::PoseSample> none;
  EXPECT_THROW(bp::fit_pose_calibration(none, bp::PoseFitMethod::kDesignDocument), std::runtime_error);
}

TEST(RigidBodyAcceleration, AConstantSlewPullsEachUnitInwardByOmegaSquaredR) {
  const bc::Kinematics k;
  const bc::JointState q = boom_at(20, -70);
  bp::JointMotion m;
  m.rate_radps[0] = 0.5;
  for (int unit = 2; unit <= 5; ++unit) {
    const Eigen::Isometry3d t = k.unit_frame(unit, q);
    const Eigen::Vector3d p = t.translation();
    const double r = std::hypot(p.x(), p.y());
    const Eigen::Vector3d a_base = t.linear() * bp::rigid_body_acceleration_in_unit(k, unit, q, m);
    EXPECT_NEAR(a_base.norm(), 0.25 * r, 1e-5) << unit;
    EXPECT_NEAR(a_base.z(), 0.0, 1e-6);
    if (r > 1e-6) {
      EXPECT_LT(a_base.dot(Eigen::Vector3d(p.x(), p.y(), 0)), 0.0) << unit;  // inward
    }
  }
}

TEST(RigidBodyAcceleration, ALiftAccelerationSwingsUnit3TangentiallyAboutTheLiftJoint) {
  // GIVEN only the lift joint accelerating from rest at 0.3 rad/s^2
  const bc::Kinematics k;
  const bc::JointState q = boom_at(30, -100);
  bp::JointMotion m;
  m.accel_radps2[1] = 0.3;
  // THEN unit 3 accelerates by alpha x r about the lift joint's axis through O2
  Eigen::Isometry3d t2 = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i < 2; ++i) t2 = t2 * bc::dh_transform(k.geometry().tip_links[i], q);
  const Eigen::Vector3d axis = t2.linear().col(2), o2 = t2.translation();
  const Eigen::Isometry3d t3 = k.unit_frame(3, q);
  const Eigen::Vector3d expected = (0.3 * axis).cross(t3.translation() - o2);
  const Eigen::Vector3d a_base = t3.linear() * bp::rigid_body_acceleration_in_unit(k, 3, q, m);
  EXPECT_NEAR((a_base - expected).norm(), 0.0, 1e-5);
  EXPECT_GT(expected.norm(), 0.5);  // 0.3 rad/s^2 over ~3 m
  // AND a unit on the column (5) does not move
  EXPECT_NEAR(bp::rigid_body_acceleration_in_unit(k, 5, q, m).norm(), 0.0, 1e-9);
}

TEST(JointAngles, TheRobustFitGivesEachRestOneVoteWhateverItsLength) {
  // GIVEN three short rests at the true offset and one long rest 0.3 deg off
  // (the tool still swinging): a sample median would follow the long rest.
  const bc::Kinematics k;
  std::vector<bp::PoseSample> drive;
  bc::JointState q = boom_at(20, -80);
  double t = 0;
  const auto rest = [&](int n, double offset_deg) {
    for (int i = 0; i < n; ++i) {
      bp::PoseSample s = sample_at(k, q, Eigen::Matrix3d::Identity());
      s.gamma_rad[4] += offset_deg * kDeg;
      s.t_s = t;
      t += 0.01;
      drive.push_back(s);
    }
    t += 5.0;
    q.q2_rad += 8 * kDeg;  // the next rest elsewhere
  };
  rest(50, 0.0);
  rest(400, 0.3);
  rest(50, 0.0);
  rest(50, 0.0);
  const bp::PoseCalibration cal = bp::fit_pose_calibration(drive, bp::PoseFitMethod::kRobust);
  EXPECT_EQ(cal.rests, 4u);
  const bp::PoseCalibration truth =
      bp::fit_pose_calibration({drive[0], drive[460], drive[520]}, bp::PoseFitMethod::kRobust);
  EXPECT_NEAR(cal.beta2_rad, truth.beta2_rad, 0.01 * kDeg);
}
