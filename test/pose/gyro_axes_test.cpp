// The gyro-against-joints fit of calib pose (gyro_axes.hpp).
#include "boomsense/pose/gyro_axes.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "boomsense/pose/joint_angles.hpp"

namespace bp = boomsense::pose;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A drive: the joint and the slew move in turns (raised-cosine rate pulses),
// the unit's gyro sees G (gain and cross-axis) times the true body rate
// about axes a (joint) and the vertical, plus a bias and noise. The vertical
// is z at joint angle 0 and, as on a crane, turns about a by -theta in the
// unit's frame as the joint turns it by theta.
struct Drive {
  Eigen::Vector3d a = Eigen::Vector3d(1, 0.05, -0.04).normalized();
  Eigen::Vector3d z = Eigen::Vector3d(0.03, -1, 0.02).normalized();
  Eigen::Matrix3d g = (Eigen::Matrix3d() << 1.022, 0.01, -0.008, 0.004, 0.978, 0.012, -0.006, 0.009, 1.015).finished();
  Eigen::Vector3d bias = Eigen::Vector3d(0.002, -0.001, 0.0015);
  bool slews = true, joint_moves = true;
  double joint_rate_radps = 0.25;  // peak
  double theta_start_rad = 0.0;

  // z made perpendicular to a: the crane's axes are.
  Eigen::Vector3d slew_axis() const { return (z - z.dot(a) * a).normalized(); }
  // The vertical in the unit's frame at joint angle theta.
  Eigen::Vector3d vertical(double theta) const { return Eigen::AngleAxisd(-theta, a).toRotationMatrix() * slew_axis(); }

  void feed(bp::GyroAxisFit& fit, uint32_t seed, bool rides_joint = true) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.003);
    // 0.25 s windows: the gyro integrated, the joints' turns summed.
    Eigen::Vector3d integral = Eigen::Vector3d::Zero();
    double joint = 0, slew = 0, theta = theta_start_rad, theta_at_start = theta;
    for (int i = 0; i < 120000; ++i) {
      const double t = i * 0.001;
      const double phase = std::fmod(t, 12.0);
      const auto pulse = [](double x, double len) {
        return x > 0 && x < len ? 0.5 * (1 - std::cos(2 * M_PI * x / len)) : 0.0;
      };
      // The joint goes one way, the slew both ways, the joint back, the slew
      // both ways at the other angle: it slews at two poses.
      const double rj = joint_moves ? joint_rate_radps * (pulse(phase, 3.0) - pulse(phase - 6.0, 3.0)) : 0.0;
      const double rs = slews ? 0.4 * (pulse(phase - 3.0, 1.5) - pulse(phase - 4.5, 1.5) + pulse(phase - 9.0, 1.5) -
                                       pulse(phase - 10.5, 1.5))
                              : 0.0;
      const Eigen::Vector3d w =
          g * (rj * a + rs * vertical(theta)) + bias + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      integral += w * 0.001;
      joint += rj * 0.001;
      slew += rs * 0.001;
      theta += rj * 0.001;
      if (i % 250 == 249) {
        fit.add(integral, joint, slew, rides_joint ? 0.5 * (theta_at_start + theta) : 0.0, 0.25);
        integral.setZero();
        joint = slew = 0;
        theta_at_start = theta;
      }
    }
  }

  // The fit of this drive by a unit that rides the joint (or sits on the slew
  // column); `why` says why when there is none.
  auto fitted(bool rides_joint, uint32_t seed, std::string& why) const {
    bp::GyroAxisFit fit(rides_joint);
    feed(fit, seed, rides_joint);
    return fit.fit({}, why);
  }
};

}  // namespace

TEST(GyroAxisFit, GivenADriveOfBothJointsThenTheCorrectionUndoesTheGyrosGainAlongThemAndFindsTheAxis) {
  const Drive d;
  std::string why;
  const auto cal = d.fitted(true, 1, why);
  ASSERT_TRUE(cal) << why;
  ASSERT_TRUE(cal->joint_axis);
  // The axis as this gyro sees it is G a (normalised); the correction maps the
  // measured rates about both axes back to unit rates about them.
  const Eigen::Vector3d seen = (d.g * d.a).normalized();
  EXPECT_LT(std::acos(std::min(1.0, cal->joint_axis->dot(seen))), 0.05 * kDeg);
  EXPECT_NEAR(cal->joint_gain, (d.g * d.a).norm(), 1e-3);
  EXPECT_NEAR((cal->correction * d.g * d.a).norm(), 1.0, 1e-3);
  // The drive slews at joint angles 0 and 0.375 rad (pulse area 0.25 * 1.5).
  for (const double theta : {0.0, 0.375}) EXPECT_NEAR((cal->correction * d.g * d.vertical(theta)).norm(), 1.0, 2e-3);
  EXPECT_GT(cal->joint_travel_rad, 1.0);
  EXPECT_LT(cal->residual_radps, 0.004);
}

TEST(GyroAxisFit, WithoutEnoughMotionThereIsNoFitAndItSaysWhy) {
  Drive d;
  d.slews = false;
  d.joint_moves = false;
  std::string why;
  EXPECT_FALSE(d.fitted(true, 2, why));
  EXPECT_NE(why.find("deg"), std::string::npos);
}

TEST(GyroAxisFit, AUnitOnTheSlewColumnGetsItsSlewGainOnly) {
  Drive d;
  d.joint_moves = false;
  std::string why;
  const auto cal = d.fitted(false, 3, why);
  ASSERT_TRUE(cal) << why;
  EXPECT_FALSE(cal->joint_axis);
  EXPECT_NEAR((cal->correction * d.g * d.slew_axis()).norm(), 1.0, 1e-3);
}

// A unit on the outer boom pitches by tens of degrees between the poses it
// slews in: the vertical turns in its frame. A fixed slew direction comes out
// short by the mean cosine of that turn (a simulated crane's drive gave 0.91)
// and its correction then scales every slew up by as much, a false tilt rate
// in slews that is odd in the slew rate.
TEST(GyroAxisFit, GivenSlewsAtPosesFarApartThenTheSlewGainStillComesOutRight) {
  Drive d;
  d.joint_rate_radps = 0.6;  // the poses 0.9 rad (52 deg) apart
  d.theta_start_rad = -0.45;
  std::string why;
  const auto cal = d.fitted(true, 4, why);
  ASSERT_TRUE(cal) << why;
  // The slew axis at the drive's mean slewing pose, 0.
  EXPECT_NEAR(cal->slew_gain, (d.g * d.vertical(0.0)).norm(), 2e-3);
  EXPECT_NEAR(cal->joint_gain, (d.g * d.a).norm(), 1e-3);
  for (const double theta : {-0.45, 0.0, 0.45})
    EXPECT_NEAR((cal->correction * d.g * d.vertical(theta)).norm(), 1.0, 2e-3) << "theta " << theta;
  // The joint's axis agrees with the one of the windows without slew (the
  // drive moves the joint and the slew in turns), which needs no slew model.
  ASSERT_TRUE(cal->slew_free_axis_deg);
  EXPECT_GT(cal->slew_free_windows, 100u);
  EXPECT_LT(*cal->slew_free_axis_deg, 0.05);
}

TEST(GyroAxisFit, WhenTheJointNeverMovesWithoutTheSlewThereIsNoSlewFreeCheck) {
  Drive d;
  d.joint_moves = false;  // the slew-free windows turn no joint
  std::string why;
  const auto cal = d.fitted(true, 5, why);
  ASSERT_TRUE(cal) << why;
  EXPECT_FALSE(cal->slew_free_axis_deg);
}

TEST(PlaneAxes, AboutAMeasuredAxisKeepTheNominalSenseAndZero) {
  bp::PlaneAxes nominal;
  nominal.axis = Eigen::Vector3d::UnitX();
  nominal.e1 = Eigen::Vector3d::UnitY();
  nominal.e2 = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d measured =
      -Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix() * Eigen::Vector3d::UnitX();
  const bp::PlaneAxes p = bp::plane_axes_about(measured, nominal);
  EXPECT_GT(p.axis.dot(nominal.axis), 0.99);  // flipped back to the joint's sense
  EXPECT_NEAR(p.e1.dot(p.axis), 0.0, 1e-12);
  EXPECT_NEAR(p.e2.dot(p.axis), 0.0, 1e-12);
  // gamma of a vector in the nominal plane barely changes
  const Eigen::Vector3d up = Eigen::Vector3d(0, std::cos(0.3), std::sin(0.3));
  EXPECT_NEAR(bp::gravity_angle(p, up), bp::gravity_angle(nominal, up), 0.1 * kDeg);
}
