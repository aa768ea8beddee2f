// The simulator's physics against closed-form answers.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "boomsense/crane/kinematics.hpp"
#include "boomsense/sim/programme.hpp"
#include "boomsense/sim/scene.hpp"

namespace bs = boomsense::sim;
namespace bc = boomsense::crane;
using Eigen::Vector3d;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// Level ground and rigid hydraulics: the closed-form answers below assume a
// joint that follows its commanded track exactly (hydraulic compliance has
// its own tests in realism_test.cpp). Mounting and deflection stay on: the
// checks use the unit's true frame, so they must hold with them.
bs::SimParams level_params() {
  bs::SimParams p;
  p.chassis.roll0_deg = 0;
  p.chassis.pitch0_deg = 0;
  p.chassis.tilt_per_reach_deg_per_m = 0;
  p.hydraulics.enabled = 0;
  p.engine.enabled = 0;  // the closed forms are for a crane without the engine's vibration
  return p;
}

// A programme holding the initial pose, with one slew move of `angle` at
// `rate` starting at t = 1 s.
bs::Programme slew_programme(const bs::SimParams& p, double angle_rad, double rate_radps, double ramp_s) {
  const auto& m = p.motion.initial;
  bs::Programme prog;
  prog.name = "test-slew";
  const double values[5] = {m[0] * kDeg, m[1] * kDeg, m[2] * kDeg, m[3], m[4] * kDeg};
  for (size_t j = 0; j < 5; ++j) prog.joints[j] = bs::JointTrack(values[j]);
  const double duration = angle_rad / rate_radps + ramp_s;  // cruise at exactly `rate`
  prog.joints[0].add(bs::Move{1.0, duration, ramp_s, values[0], values[0] + angle_rad});
  prog.duration_s = 1.0 + duration + 5.0;
  return prog;
}
}  // namespace

TEST(ScenePhysics, GivenStillCraneWhenSampledThenEveryUnitReadsGravityOnly) {
  auto p = bs::SimParams{};  // tilted chassis: gravity is not along base z; mounting, deflection on
  p.engine.enabled = 0;      // the running engine's vibration is tested in realism_test.cpp
  const bc::Kinematics k;
  bs::Scene scene(k, p, bs::build_programme(bs::ProgrammeKind::kStill, p, k, 1, 10.0), 1);
  for (int unit = 1; unit <= 6; ++unit) {
    for (double t : {0.0, 0.5, 3.2, 9.9}) {
      const auto s = scene.sample(unit, t);
      EXPECT_NEAR(vec(s.specific_force_mps2).norm(), 9.81, 1e-5) << "unit " << unit << " t " << t;
      EXPECT_NEAR(vec(s.angular_rate_radps).norm(), 0.0, 1e-7) << "unit " << unit;
      // ...and the vector points away from the Earth.
      const Vector3d up_world = scene.world_from_unit(unit, t).linear() * vec(s.specific_force_mps2);
      EXPECT_NEAR(up_world.z(), 9.81, 1e-5);
    }
  }
}

TEST(ScenePhysics, GivenConstantRateSlewWhenCruisingThenUnitReadsOmegaSquaredRInwards) {
  const auto p = level_params();
  const bc::Kinematics k;
  const double w = 20 * kDeg;  // rad/s
  bs::Scene scene(k, p, slew_programme(p, 120 * kDeg, w, 1.0), 1);
  for (int unit : {2, 3, 4}) {
    for (double t : {2.5, 3.7, 5.0}) {  // inside the cruise (1 + ramp .. 1 + duration - ramp)
      const auto T = scene.world_from_unit(unit, t);
      const auto s = scene.sample(unit, t);
      const Vector3d f_world = T.linear() * vec(s.specific_force_mps2);
      const Vector3d r(T.translation().x(), T.translation().y(), 0.0);  // from the slew axis
      const Vector3d expected = -w * w * r + Vector3d(0, 0, 9.81);
      EXPECT_NEAR((f_world - expected).norm(), 0.0, 1e-5) << "unit " << unit << " t " << t;
      EXPECT_GT(r.norm(), 1.0);
      const Vector3d w_world = T.linear() * vec(s.angular_rate_radps);
      EXPECT_NEAR((w_world - Vector3d(0, 0, w)).norm(), 0.0, 1e-7);
    }
  }
}

TEST(ScenePhysics, GivenSlewRampWhenAcceleratingThenTangentialTermAppears) {
  const auto p = level_params();
  const bc::Kinematics k;
  const double w = 20 * kDeg, ramp = 1.0;
  const auto prog = slew_programme(p, 120 * kDeg, w, ramp);
  bs::Scene scene(k, p, prog, 1);
  const double t = 1.0 + ramp / 2.0;  // peak angular acceleration of the raised-cosine ramp
  const auto js = prog.joints[0].at(t);
  const auto T = scene.world_from_unit(4, t);
  const Vector3d r(T.translation().x(), T.translation().y(), 0.0);
  const Vector3d expected = Vector3d(0, 0, js.qdd).cross(r) - js.qd * js.qd * r + Vector3d(0, 0, 9.81);
  const Vector3d f_world = T.linear() * vec(scene.sample(4, t).specific_force_mps2);
  EXPECT_NEAR((f_world - expected).norm(), 0.0, 1e-5);
  EXPECT_GT(std::abs(js.qdd) * r.norm(), 0.1);  // the term is not negligible
}

TEST(ScenePhysics, GivenMotionProgrammeWhenGyroIntegratedThenMatchesDhRotation) {
  // Every realism on (compliance, deflection, mounting, tilted chassis): a
  // slew and a transfer move that stop abruptly, so the joints ring and the
  // tool sways.
  const auto p = bs::SimParams{};
  const bc::Kinematics k;
  auto prog = bs::build_programme(bs::ProgrammeKind::kStill, p, k, 5, 20.0);
  const double q1 = p.motion.initial[0] * kDeg, q3 = p.motion.initial[2] * kDeg;
  prog.joints[0].add(bs::Move{2.5, 4.0, 1.0, q1, q1 + 40 * kDeg, 0.1});
  prog.joints[2].add(bs::Move{3.0, 3.0, 0.8, q3, q3 + 15 * kDeg, 0.1});
  bs::Scene scene(k, p, prog, 5);
  for (int unit : {1, 3, 5}) {
    const double t0 = 2.0, t1 = 14.0, dt = 1e-3;  // spans a slew and the tool's sway
    Eigen::Matrix3d R = scene.world_from_unit(unit, t0).linear();
    for (double t = t0; t < t1 - 1e-9; t += dt) {
      // Midpoint rule: R <- R exp([w(t + dt/2)] dt).
      const Vector3d w = vec(scene.sample(unit, t + dt / 2).angular_rate_radps);
      if (w.norm() > 0) R = R * Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix();
    }
    const Eigen::Matrix3d R_true = scene.world_from_unit(unit, t1).linear();
    const double err = Eigen::AngleAxisd(R_true.transpose() * R).angle();
    EXPECT_LT(err, 1e-4) << "unit " << unit;
    EXPECT_GT(Eigen::AngleAxisd(R_true.transpose() * scene.world_from_unit(unit, t0).linear()).angle(), 0.05)
        << "unit " << unit << " should have turned";
  }
}

TEST(ScenePhysics, GivenStrikeWhenWaveTravelsThenUnitKFirstMovesWhenTheFastestComponentArrives) {
  // Flexural waves: the highest component of the band travels fastest, at
  // the group speed 2 kappa sqrt(2 pi f); nothing moves before it arrives.
  auto p = level_params();
  p.waves.flexural_kappa_m_per_sqrt_s = {12.0, 12.0};
  p.waves.band_hz = {20.0, 320.0};
  p.waves.components = 8;
  const bc::Kinematics k;
  bs::Programme prog = bs::build_programme(bs::ProgrammeKind::kStill, p, k, 1, 4.0);
  bs::Impact strike;
  strike.t_s = 1.0;
  const auto q =
      bc::JointState{0, p.motion.initial[1] * kDeg, p.motion.initial[2] * kDeg, p.motion.initial[3], 0, 0, 0};
  strike.arc_m = k.span_arc_m(3, 0.3, q);  // between units 3 and 4
  strike.peak_mps2 = 30.0;
  strike.direction_base = {0, 1, 0};
  prog.impacts.push_back(strike);
  bs::Scene with(k, p, prog, 1);
  bs::Scene without(k, p, prog, 1);
  without.set_vibration_enabled(false);
  const double f_top = 20.0 * std::pow(320.0 / 20.0, 7.5 / 8.0);  // the highest log-spaced band centre
  const double c_top = 2.0 * 12.0 * std::sqrt(2.0 * std::numbers::pi * f_top);
  const auto s = with.true_unit_arcs(with.joint_tracks(strike.t_s));
  for (int unit = 1; unit <= 5; ++unit) {
    const double d = std::abs(s[static_cast<size_t>(unit - 1)] - strike.arc_m);
    const double expected = strike.t_s + d / c_top;
    double first = -1;
    for (double t = 0.99; t < 1.05; t += 2e-5) {
      const Vector3d diff =
          vec(with.sample(unit, t).specific_force_mps2) - vec(without.sample(unit, t).specific_force_mps2);
      if (diff.norm() > 1e-9) {
        first = t;
        break;
      }
    }
    EXPECT_NEAR(first, expected, 3e-5) << "unit " << unit << " at " << d << " m";
  }
  EXPECT_EQ(with.impacts().size(), 1u);
  EXPECT_EQ(with.impacts()[0].span, 3);
  // The true units sit a few centimetres off Table 2: the position is near, not at, 0.3.
  EXPECT_NEAR(with.impacts()[0].position, 0.3, 0.05);
  EXPECT_GT(with.impacts()[0].arrival[2].amplitude_mps2, with.impacts()[0].arrival[0].amplitude_mps2);
}

TEST(ScenePhysics, GivenQuickTransferMoveWhenStoppedThenToolSwaysAndDecays) {
  const auto p = level_params();
  const bc::Kinematics k;
  auto prog = bs::build_programme(bs::ProgrammeKind::kStill, p, k, 1, 50.0);
  const double q3 = p.motion.initial[2] * kDeg;
  prog.joints[2] = bs::JointTrack(q3);
  prog.joints[2].add(bs::Move{1.0, 0.6, 0.15, q3, q3 + 6 * kDeg});
  bs::Scene scene(k, p, prog, 1);
  auto peak = [&](double a, double b) {
    double m = 0;
    for (double t = a; t < b; t += 0.01) m = std::max(m, std::abs(scene.joints(t).sway_y_rad));
    return m;
  };
  const double early = peak(2.0, 6.0), late = peak(40.0, 43.0);
  EXPECT_GT(early, 0.01);                                   // a parallel swing was induced
  EXPECT_LT(late, 0.5 * early);                             // and is damped
  EXPECT_LT(std::abs(scene.joints(3.0).sway_x_rad), 1e-6);  // no perpendicular swing
}

TEST(ScenePhysics, GivenLongRunWhenAskedForAnEarlierTimeThenSameValuesAsAFreshScene) {
  // The pendulum grid keeps a window; asking before it integrates again.
  const auto p = bs::SimParams{};
  const bc::Kinematics k;
  const auto prog = bs::build_programme(bs::ProgrammeKind::kMotion, p, k, 2, 40.0);
  bs::Scene fresh(k, p, prog, 2);
  bs::Scene used(k, p, prog, 2);
  used.set_sway_window_s(2.0);  // so 30 s of history is trimmed
  const auto late = used.sample(1, 32.0);
  const auto early_used = used.sample(1, 25.0);
  const auto early_fresh = fresh.sample(1, 25.0);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(early_used.specific_force_mps2[i], early_fresh.specific_force_mps2[i]);
    EXPECT_EQ(early_used.angular_rate_radps[i], early_fresh.angular_rate_radps[i]);
    EXPECT_EQ(used.sample(1, 32.0).specific_force_mps2[i], late.specific_force_mps2[i]);
  }
}
