// The phenomena that make the simulator disagree with the estimator's
// assumptions (issue 12 item 2), each against its model's closed form or a
// measurement on the simulator's own output.
#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "boomsense/crane/config.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/protocol/frame.hpp"
#include "boomsense/sim/can_bus.hpp"
#include "boomsense/sim/crane_instance.hpp"
#include "boomsense/sim/deflection.hpp"
#include "boomsense/sim/hydraulics.hpp"
#include "boomsense/sim/imu_model.hpp"
#include "boomsense/sim/programme.hpp"
#include "boomsense/sim/scene.hpp"
#include "boomsense/sim/session.hpp"
#include "boomsense/sim/waves.hpp"

namespace bs = boomsense::sim;
namespace bc = boomsense::crane;
using Eigen::Vector3d;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
double angle_between(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

bs::Programme still(const bs::SimParams& p, const bc::Kinematics& k, double duration_s) {
  return bs::build_programme(bs::ProgrammeKind::kStill, p, k, 1, duration_s);
}

// Holds the given pose (q1..q3 deg, q4 m).
bs::Programme hold(const bs::SimParams& p, const bc::Kinematics& k, double q2_deg, double q3_deg, double q4_m) {
  auto prog = still(p, k, 5.0);
  prog.joints[1] = bs::JointTrack(q2_deg * kDeg);
  prog.joints[2] = bs::JointTrack(q3_deg * kDeg);
  prog.joints[3] = bs::JointTrack(q4_m);
  return prog;
}
}  // namespace

// --- mounting ---------------------------------------------------------------

TEST(Mounting, GivenMisalignedUnitsWhenStillThenUpVectorDiffersFromRigidDhByTheDrawnRotation) {
  bs::SimParams p;
  p.deflection.enabled = 0;  // only the clamps differ from Table 2
  p.engine.enabled = 0;
  const bc::Kinematics k;
  bs::Scene scene(k, p, still(p, k, 5.0), 1);
  double largest = 0.0;
  for (int unit = 2; unit <= 6; ++unit) {
    const Vector3d f = vec(scene.sample(unit, 1.0).specific_force_mps2);
    const Eigen::Matrix3d R_rigid = scene.rigid_world_from_unit(unit, 1.0).linear();
    const Vector3d f_rigid = R_rigid.transpose() * Vector3d(0, 0, 9.81);
    const Eigen::Matrix3d R_mount = scene.instance().mounting[static_cast<size_t>(unit - 1)].transform().linear();
    // f_true = R_mount^T f_rigid exactly: the drawn rotation, nothing else.
    EXPECT_NEAR((R_mount * f - f_rigid).norm(), 0.0, 1e-6) << "unit " << unit;
    const double expected = angle_between(R_mount.transpose() * f_rigid, f_rigid);
    EXPECT_NEAR(angle_between(f, f_rigid), expected, 1e-6) << "unit " << unit;
    const auto& a = scene.instance().mounting[static_cast<size_t>(unit - 1)].angles_rad;
    EXPECT_LE(angle_between(f, f_rigid), std::abs(a[0]) + std::abs(a[1]) + std::abs(a[2]) + 1e-9);
    for (double x : a) EXPECT_LE(std::abs(x), p.mounting.misalignment_max_deg * kDeg + 1e-12);
    largest = std::max(largest, angle_between(f, f_rigid));
  }
  EXPECT_GT(largest, 0.5 * kDeg);  // a few degrees, not nothing
  // Without misalignment the unit reads the rigid chain's up vector.
  p.mounting.enabled = 0;
  bs::Scene square(k, p, still(p, k, 5.0), 1);
  const Vector3d f = vec(square.sample(3, 1.0).specific_force_mps2);
  EXPECT_NEAR(angle_between(f, square.rigid_world_from_unit(3, 1.0).linear().transpose() * Vector3d(0, 0, 1)), 0.0,
              1e-7);
}

TEST(Mounting, GivenTwoHardwareSeedsThenTheCranesDiffer) {
  bs::SimParams p;
  const auto a = bs::draw_crane_instance(p, 1);
  const auto b = bs::draw_crane_instance(p, 2);
  EXPECT_NE(a.mounting[2].angles_rad, b.mounting[2].angles_rad);
  EXPECT_NE(a.boom.inner_ei_nm2, b.boom.inner_ei_nm2);
  EXPECT_NE(a.hydraulics[1].frequency_hz, b.hydraulics[1].frequency_hz);
  EXPECT_NE(a.waves.mount_frequency_hz[3], b.waves.mount_frequency_hz[3]);
  EXPECT_NE(a.ecu.offset[1], b.ecu.offset[1]);
  EXPECT_EQ(bs::draw_crane_instance(p, 1).mounting[2].angles_rad, a.mounting[2].angles_rad);  // deterministic
}

// --- deflection -------------------------------------------------------------

TEST(Deflection, GivenTextbookCantileversThenSlopesMatchClosedForms) {
  const double L = 3.0, EI = 2e6;
  // Uniform load: tip slope w L^3 / (6 EI); tip force: P L^2 / (2 EI); end moment: M L / EI.
  EXPECT_NEAR(bs::cantilever_slope_rad(L, EI, -500.0, 0, 0, L), -500.0 * 27.0 / (6 * EI), 1e-15);
  EXPECT_NEAR(bs::cantilever_slope_rad(L, EI, 0, -800.0, 0, L), -800.0 * 9.0 / (2 * EI), 1e-15);
  EXPECT_NEAR(bs::cantilever_slope_rad(L, EI, 0, 0, 1200.0, L), 1200.0 * 3.0 / EI, 1e-15);
  EXPECT_EQ(bs::cantilever_slope_rad(L, EI, -500.0, -800.0, 100.0, 0.0), 0.0);  // clamped end
  // Half way along a uniformly loaded cantilever: w/(6EI) (3L^2 x - 3L x^2 + x^3).
  EXPECT_NEAR(bs::cantilever_slope_rad(L, EI, -500.0, 0, 0, 1.5),
              -500.0 / (6 * EI) * (3 * 9 * 1.5 - 3 * 3 * 2.25 + 3.375), 1e-15);
}

TEST(Deflection, GivenHorizontalBoomThenUnitsDroopByTheSummedCantileverSlopes) {
  bs::BoomStructure b;
  b.enabled = true;
  b.inner_mass_kg_per_m = 50, b.outer_mass_kg_per_m = 35, b.inner_ei_nm2 = 6e6, b.outer_ei_nm2 = 2.5e6;
  b.tool_mass_kg = 60, b.column_stiffness_nm_per_rad = 2e7, b.telescope_play_rad = 0.001,
  b.telescope_play_moment_nm = 400;
  const double g = 9.81, L1 = 3.0, L2 = 2.5;
  // Boom straight out along +x (slew 0), level.
  const Vector3d o2(0.1, 0, 1.6), o3 = o2 + Vector3d(L1, 0, 0), tip = o3 + Vector3d(L2, 0, 0);
  const bs::BoomBending bend(b, g, tip, o3, o2, 0.0);
  const double M3 = -g * (35 * L2 * L2 / 2 + 60 * L2);
  const double inner = -50 * g * L1 * L1 * L1 / (6 * 6e6) - g * (35 * L2 + 60) * L1 * L1 / (2 * 6e6) + M3 * L1 / 6e6;
  const double outer = -35 * g * L2 * L2 * L2 / (6 * 2.5e6) - 60 * g * L2 * L2 / (2 * 2.5e6);
  const double foot = -g * (50 * L1 * (0.1 + L1 / 2) + 35 * L2 * (0.1 + L1 + L2 / 2) + 60 * (0.1 + L1 + L2)) / 2e7;
  EXPECT_NEAR(bend.inner_tip_rad(), inner, 1e-12);
  EXPECT_NEAR(bend.outer_tip_rad(), outer, 1e-12);
  EXPECT_NEAR(bend.column_rad(), foot, 1e-12);
  EXPECT_NEAR(bend.unit_angle_rad(2, tip), foot + inner + outer + 0.001 * std::tanh(M3 / 400), 1e-12);
  EXPECT_NEAR(bend.unit_angle_rad(5, Vector3d(0, 0, 1.5)), foot, 1e-15);
  EXPECT_LT(bend.unit_angle_rad(2, tip), bend.unit_angle_rad(3, o3 + Vector3d(0.5, 0, 0)));  // more droop further out
  EXPECT_LT(bend.unit_angle_rad(3, o3), 0.0);
  // The axis turns the boom's outer end down for a negative angle.
  const Vector3d along_bent = Eigen::AngleAxisd(-0.01, bend.axis_base()) * Vector3d::UnitX();
  EXPECT_LT(along_bent.z(), 0.0);
  // A vertical outer boom carries no bending load of its own.
  const bs::BoomBending upright(b, g, o3 + Vector3d(0, 0, L2), o3, o2, 0.0);
  EXPECT_NEAR(upright.outer_tip_rad(), 0.0, 1e-15);
}

TEST(Deflection, GivenPosesWhenStillThenUnitTiltAgainstRigidChainChangesWithLiftTransferAndExtension) {
  bs::SimParams p;
  p.mounting.enabled = 0;  // only the bending differs from the rigid chain
  p.engine.enabled = 0;
  p.chassis.tilt_per_reach_deg_per_m = 0, p.chassis.roll0_deg = 0, p.chassis.pitch0_deg = 0;
  const bc::Kinematics k;
  auto tilt_deg = [&](double q2, double q3, double q4, int unit) {
    bs::Scene scene(k, p, hold(p, k, q2, q3, q4), 1);
    const Vector3d f = vec(scene.sample(unit, 1.0).specific_force_mps2);
    const Vector3d f_rigid = scene.rigid_world_from_unit(unit, 1.0).linear().transpose() * Vector3d(0, 0, 9.81);
    const double measured = angle_between(f, f_rigid);
    // Gravity is normal to the bending axis: the angle between the vectors is the bending angle.
    EXPECT_NEAR(measured,
                std::abs(scene.bending(1.0).unit_angle_rad(unit, scene.rigid_world_from_unit(unit, 1.0).translation())),
                1e-7);
    return measured / kDeg;
  };
  // Outer boom out horizontally (q3 = -90 with the inner boom level) vs raised; extension in vs out.
  const double out_short = tilt_deg(0, -90, 1.8, 2), out_long = tilt_deg(0, -90, 3.2, 2);
  const double raised = tilt_deg(40, -40, 1.8, 2);
  EXPECT_GT(out_short, 0.05);
  EXPECT_GT(out_long, out_short * 1.2);
  EXPECT_LT(raised, out_short);
  EXPECT_NE(tilt_deg(0, -90, 1.8, 4), tilt_deg(30, -90, 1.8, 4));
  EXPECT_LT(out_long, 1.0);  // tenths of a degree, not degrees
}

// --- hydraulics -------------------------------------------------------------

TEST(Hydraulics, GivenValveClosedAbruptlyThenJointOvershootsAndRingsAtItsNaturalFrequency) {
  const double f = 2.5, zeta = 0.08;
  bs::JointTrack track(0.0);
  track.add(bs::Move{1.0, 3.0, 1.0, 0.0, 0.3, 0.05});  // smooth start, slammed shut at t = 4
  const bs::JointCompliance c(track, f, zeta);
  // Zero crossings and peaks after the stop.
  std::vector<double> crossings, peaks;
  double prev = c.at(4.2), prev_d = 0.0;
  for (double t = 4.2 + 1e-4; t < 8.0; t += 1e-4) {
    const double e = c.at(t);
    if ((e > 0) != (prev > 0)) crossings.push_back(t);
    const double d = e - prev;
    if (prev_d > 0 && d <= 0 && e > 0) peaks.push_back(e);
    prev = e;
    prev_d = d;
  }
  ASSERT_GE(crossings.size(), 6u);
  const double period = 2.0 * (crossings[5] - crossings[1]) / 4.0;
  EXPECT_NEAR(period, 1.0 / (f * std::sqrt(1 - zeta * zeta)), 0.002);
  ASSERT_GE(peaks.size(), 3u);
  // Logarithmic decrement per period: 2 pi zeta / sqrt(1 - zeta^2).
  EXPECT_NEAR(std::log(peaks[0] / peaks[1]), 2 * kPi * zeta / std::sqrt(1 - zeta * zeta), 0.01);
  // Overshoot: the joint runs past its target when stopped.
  double most = 0.0;
  for (double t = 4.0; t < 4.5; t += 1e-3) most = std::max(most, c.at(t));
  EXPECT_GT(most, 0.002);
  // A smooth stop barely excites it.
  bs::JointTrack smooth(0.0);
  smooth.add(bs::Move{1.0, 3.0, 1.0, 0.0, 0.3, 1.0});
  const bs::JointCompliance cs(smooth, f, zeta);
  double smooth_most = 0.0;
  for (double t = 4.0; t < 6.0; t += 1e-3) smooth_most = std::max(smooth_most, std::abs(cs.at(t)));
  EXPECT_LT(smooth_most, 0.1 * most);
}

TEST(Hydraulics, GivenComplianceThenItSolvesTheSecondOrderEquationDrivenByTheCommandedAcceleration) {
  const double f = 1.7, zeta = 0.12, w = 2 * kPi * f;
  bs::JointTrack track(0.1);
  track.add(bs::Move{0.5, 2.0, 0.3, 0.1, -0.2, 0.1});
  track.add(bs::Move{3.0, 1.5, 0.2, -0.2, 0.4, 0.4});
  const bs::JointCompliance c(track, f, zeta);
  const double h = 1e-4;
  for (double t : {0.6, 0.75, 2.45, 2.6, 3.1, 3.3, 4.4, 5.0, 7.0}) {
    const double e = c.at(t), ed = (c.at(t + h) - c.at(t - h)) / (2 * h),
                 edd = (c.at(t + h) - 2 * e + c.at(t - h)) / (h * h);
    const double qdd = track.at(t).qdd;
    EXPECT_NEAR(edd + 2 * zeta * w * ed + w * w * e, -qdd, 1e-3 * (1.0 + std::abs(qdd))) << "t " << t;
  }
  EXPECT_EQ(bs::JointCompliance(track, 0.0, zeta).at(1.0), 0.0);  // rigid
  EXPECT_EQ(c.at(0.2), 0.0);                                      // before any move
}

TEST(Hydraulics, GivenSceneWithAbruptStopThenTrueJointRingsAroundTheCommandedOne) {
  bs::SimParams p;
  const bc::Kinematics k;
  auto prog = still(p, k, 10.0);
  const double q2 = p.motion.initial[1] * kDeg;
  prog.joints[1].add(bs::Move{1.0, 2.0, 0.5, q2, q2 + 5 * kDeg, 0.08});
  bs::Scene scene(k, p, prog, 1);
  double dev = 0.0;
  for (double t = 3.0; t < 4.0; t += 1e-3)
    dev = std::max(dev, std::abs(scene.joint_tracks(t).q2_rad - scene.commanded(t).q2_rad));
  EXPECT_GT(dev, 0.05 * kDeg);
  EXPECT_LT(std::abs(scene.joint_tracks(9.9).q2_rad - scene.commanded(9.9).q2_rad), 0.1 * dev);  // and it settles
}

// --- waves ------------------------------------------------------------------

namespace {
struct Strike {
  bs::SimParams p;
  bc::Kinematics k;
  std::unique_ptr<bs::Scene> scene;
  double t = 1.0;
};

Strike strike_at(int span, double position, double peak, double contact_s = 0.002) {
  Strike s;
  s.p.chassis.tilt_per_reach_deg_per_m = 0;
  s.p.engine.enabled = 0;
  auto prog = still(s.p, s.k, 3.0);
  const auto q =
      bc::JointState{0, s.p.motion.initial[1] * kDeg, s.p.motion.initial[2] * kDeg, s.p.motion.initial[3], 0, 0, 0};
  bs::Impact i;
  i.t_s = s.t;
  i.arc_m = s.k.span_arc_m(span, position, q);
  i.peak_mps2 = peak;
  i.direction_base = {0, 1, 0};
  i.contact_s = contact_s;
  i.kind = "boom-strike";
  prog.impacts.push_back(i);
  s.scene = std::make_unique<bs::Scene>(s.k, s.p, prog, 1);
  return s;
}

// RBJ band-pass biquad (constant 0 dB peak gain) at f0, quality Q, rate fs.
std::vector<double> bandpass(const std::vector<double>& x, double f0, double Q, double fs) {
  const double w0 = 2 * kPi * f0 / fs, alpha = std::sin(w0) / (2 * Q);
  const double a0 = 1 + alpha, b0 = alpha / a0, b2 = -alpha / a0, a1 = -2 * std::cos(w0) / a0, a2 = (1 - alpha) / a0;
  std::vector<double> y(x.size());
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  for (size_t n = 0; n < x.size(); ++n) {
    y[n] = b0 * x[n] + b2 * x2 - a1 * y1 - a2 * y2;
    x2 = x1, x1 = x[n], y2 = y1, y1 = y[n];
  }
  return y;
}

}  // namespace

TEST(Waves, GivenDistantUnitThenHighFrequenciesArriveBeforeLowOnesByTheFlexuralDispersion) {
  // Two units with the same, transparent mount: one at the strike, one 6 m
  // away. In narrow bands at 30 and 250 Hz, the time at which 5 % of the
  // band's energy has arrived, differenced between the units (the filters'
  // own delays cancel), is the dispersion's spread d / c_g(30) - d / c_g(250).
  bs::SimParams p;
  bs::WavePath path = bs::draw_crane_instance(p, 1).waves;
  path.joint_transmission.fill(1.0);
  path.mount_frequency_hz.fill(5000.0);
  path.mount_damping_ratio.fill(0.7);
  bs::WaveGeometry geo;
  geo.unit_arc_m = {0.0, 6.0, 20, 20, 20, 20};
  geo.joint_arc_m = {30, 30, 30, 30, 30};
  bs::WaveSource src;
  src.t_s = 0.0, src.arc_m = 0.0, src.peak_mps2 = 20.0, src.contact_s = 0.001;
  bs::Rng rng(1);
  const bs::ImpactWaves w(src, path, p.waves, geo, rng);
  const double fs = 20000.0, f_lo = 30.0, f_hi = 250.0;
  auto energy_onset = [&](int unit, double f0) {
    std::vector<double> x;
    for (double t = 0.0; t < 0.4; t += 1 / fs) {
      double a = 0, r = 0;
      w.at(unit, t, a, r);
      x.push_back(a);
    }
    const auto y = bandpass(x, f0, 4.0, fs);
    double total = 0, acc = 0;
    for (double v : y) total += v * v;
    for (size_t n = 0; n < y.size(); ++n) {
      acc += y[n] * y[n];
      if (acc >= 0.05 * total) return static_cast<double>(n) / fs;
    }
    return 1e9;
  };
  const double near_lo = energy_onset(1, f_lo), near_hi = energy_onset(1, f_hi);
  const double far_lo = energy_onset(2, f_lo), far_hi = energy_onset(2, f_hi);
  const double kappa = path.kappa_m_per_sqrt_s;
  const double predicted =
      6.0 / bs::flexural_group_speed_mps(kappa, f_lo) - 6.0 / bs::flexural_group_speed_mps(kappa, f_hi);
  EXPECT_LT(far_hi, far_lo);  // high frequencies first
  EXPECT_NEAR((far_lo - far_hi) - (near_lo - near_hi), predicted, 0.3 * predicted);
  EXPECT_NEAR(w.arrival_s(2, f_lo) - w.arrival_s(2, f_hi), predicted, 1e-12);
  EXPECT_GT(predicted, 0.005);  // milliseconds of spread over a few metres
}

TEST(Waves, GivenStrikeThenAmplitudeFallsWithDistanceAndEachUnitRingsItsOwnWay) {
  auto s = strike_at(3, 0.5, 30.0);
  const auto& w = s.scene->waves(0);
  auto trace = [&](int unit) {
    std::vector<double> x;
    for (double t = w.onset_s(unit); t < w.onset_s(unit) + 0.08; t += 1e-4) {
      double a = 0, r = 0;
      w.at(unit, t, a, r);
      x.push_back(a);
    }
    return x;
  };
  auto peak = [](const std::vector<double>& x) {
    double m = 0;
    for (double v : x) m = std::max(m, std::abs(v));
    return m;
  };
  // Units 3 and 4 bound span 3; units 2 and 5 are one span further.
  EXPECT_GT(w.amplitude_mps2(3), w.amplitude_mps2(2));
  EXPECT_GT(w.amplitude_mps2(4), w.amplitude_mps2(5));
  EXPECT_GT(w.amplitude_mps2(3), w.amplitude_mps2(1));
  EXPECT_GT(peak(trace(3)), peak(trace(1)));
  EXPECT_GT(peak(trace(4)), peak(trace(6)));
  // Waveforms differ unit to unit (mount resonance, dispersion): normalised
  // correlation of the aligned traces well below 1.
  const auto a = trace(3), b = trace(4);
  double ab = 0, aa = 0, bb = 0;
  for (size_t n = 0; n < a.size(); ++n) ab += a[n] * b[n], aa += a[n] * a[n], bb += b[n] * b[n];
  EXPECT_LT(std::abs(ab) / std::sqrt(aa * bb), 0.95);
  // The gyroscope sees the wave's rotation, a / c_p: small but there.
  double r_max = 0;
  for (double t = w.onset_s(3); t < w.onset_s(3) + 0.05; t += 1e-4) {
    double acc = 0, rate = 0;
    w.at(3, t, acc, rate);
    r_max = std::max(r_max, std::abs(rate));
  }
  EXPECT_GT(r_max, 1e-3);
  EXPECT_LT(r_max, peak(a) / 100.0);
}

TEST(Waves, GivenHardStrikeNextToUnitThenTheAccelerometerClipsAtEightG) {
  auto s = strike_at(4, 0.03, 200.0, 0.001);  // the hardest, shortest blow beside unit 4
  const auto crane = bc::parse_crane_config("[units]\n1 = 11\n2 = 12\n3 = 13\n4 = 14\n5 = 15\n6 = 16\n", "t");
  const auto hw = bs::draw_hardware(s.p, crane, 1);
  auto clipped = [&](int unit) {
    bs::Mpu6050Model mpu(hw.units[static_cast<size_t>(unit - 1)].errors, 7);
    int n = 0;
    for (double t = s.t - 0.05; t < s.t + 0.1; t += 1e-3) {
      const auto raw = mpu.measure(s.scene->sample(unit, t));
      for (int16_t v : raw.accel_raw) n += (v == 32767 || v == -32768) ? 1 : 0;
    }
    return n;
  };
  EXPECT_GT(clipped(4), 0);
  EXPECT_EQ(clipped(1), 0);
}

// --- sensors and clocks -----------------------------------------------------

TEST(Mpu6050Dlpf, GivenButterworthAt184HzThenUnitDcGainMinus3dBAtCornerAndAttenuatedAbove) {
  auto gain = [](double f) {
    bs::Butterworth2 lp(184.0, 1000.0);
    double m = 0;
    for (int n = 0; n < 4000; ++n) {
      const double y = lp.step(std::sin(2 * kPi * f * n / 1000.0));
      if (n > 2000) m = std::max(m, std::abs(y));
    }
    return m;
  };
  bs::Butterworth2 dc(184.0, 1000.0);
  EXPECT_DOUBLE_EQ(dc.step(9.81), 9.81);  // starts in steady state
  EXPECT_NEAR(dc.step(9.81), 9.81, 1e-12);
  EXPECT_NEAR(gain(10.0), 1.0, 0.01);
  EXPECT_NEAR(gain(184.0), std::sqrt(0.5), 0.03);
  EXPECT_LT(gain(400.0), 0.25);
}

TEST(Mpu6050Model, GivenDrawnErrorsThenGainFollowsTemperatureAndTheGyroFeelsAcceleration) {
  bs::ImuParams p;
  p.accel_noise_mps2 = 0, p.gyro_noise_degps = 0, p.temp_noise_degC = 0;
  bs::Rng rng(3);
  auto e = bs::draw_imu_errors(p, rng);
  e.accel_bias_coef = {}, e.accel_bias_cubic = {}, e.gyro_bias_coef = {}, e.gyro_bias_cubic = {};
  e.accel_gain = Eigen::Matrix3d::Identity();
  bs::SensorTruth t;
  t.specific_force_mps2 = {0, 0, 9.81};
  t.die_temp_degC = 25.0 + 40.0;
  bs::Mpu6050Model warm(e, 1);
  const auto raw = warm.measure(t);
  const double expected =
      9.81 * (1 + e.accel_gain_tempco[2] * 40.0) + e.accel_nonlinearity[2] * 78.48 * std::pow(9.81 / 78.48, 3);
  EXPECT_NEAR(boomsense::protocol::accel_raw_to_mps2(raw.accel_raw[2]), expected, 0.0025);
  // Still: the gyro reads its g-sensitivity times the specific force (no bias here).
  const Vector3d g_rate = e.gyro_g_sensitivity * Vector3d(0, 0, 9.81);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(boomsense::protocol::gyro_raw_to_radps(raw.gyro_raw[static_cast<size_t>(i)]),
                g_rate[i] * (1 + e.gyro_gain_tempco[static_cast<size_t>(i)] * 40.0), 3e-4);
  }
  EXPECT_GT(e.gyro_g_sensitivity.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LE(e.gyro_g_sensitivity.cwiseAbs().maxCoeff(), 0.1 * kDeg / 9.81 + 1e-15);
}

TEST(UnitTiming, GivenWarmingUnitThenItsCrystalRunsAtThePpmOfItsTemperature) {
  bs::SimParams p;
  p.timing.loss_probability = 0, p.timing.stall_rate_per_s = 0, p.timing.burst_rate_per_s = 0;
  const auto crane = bc::parse_crane_config("[units]\n1 = 11\n2 = 12\n3 = 13\n4 = 14\n5 = 15\n6 = 16\n", "t");
  auto hw = bs::draw_hardware(p, crane, 2);
  auto& dev = hw.units[5];  // unit 6: USB and loopback, small delays
  dev.crystal_ppm = 10.0, dev.crystal_tempco_ppm_per_degC = 0.3, dev.crystal_cubic_ppm_per_degC3 = 0.0;
  std::array<Eigen::Matrix3d, 6> R;
  R.fill(Eigen::Matrix3d::Identity());
  std::array<bs::ThermalModel, 6> th;
  th.fill(bs::ThermalModel{-5.0, 45.0, 15.0});  // warms quickly from -5 towards 45 degC
  bs::StillSource source(R, th, 9.81);
  bs::RecordingGenerator gen(p, hw, source, 3, 0.0, 60.0, 1700000000LL * 1000000);
  std::vector<std::pair<double, double>> pts;  // (recv s, unwrapped counter s)
  boomsense::protocol::RecordingRow row;
  double dev_s = 0;
  uint32_t last = 0;
  bool first = true;
  while (gen.next(row)) {
    if (row.frame.serial != 16) continue;
    if (!first) dev_s += static_cast<uint32_t>(row.frame.device_us - last) * 1e-6;
    last = row.frame.device_us, first = false;
    pts.emplace_back(static_cast<double>(row.recv_time_us - 1700000000LL * 1000000) * 1e-6, dev_s);
  }
  auto ppm = [&](double a, double b) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
    for (const auto& [x, y] : pts) {
      if (x < a || x >= b) continue;
      sx += x, sy += y, sxx += x * x, sxy += x * y, n += 1;
    }
    return ((n * sxy - sx * sy) / (n * sxx - sx * sx) - 1.0) * 1e6;
  };
  // Late in the run the die is at ~45 degC: 10 + 0.3 * 20 = 16 ppm; early, colder.
  EXPECT_NEAR(ppm(45, 60), 10.0 + 0.3 * (th[5].at(52.5) - 25.0), 1.0);
  EXPECT_LT(ppm(0, 10), ppm(45, 60) - 4.0);
}

TEST(UnitTiming, GivenServerStallsThenFramesWaitAndArriveInARushWithoutLoss) {
  bs::SimParams p;
  p.timing.loss_probability = 0, p.timing.burst_rate_per_s = 0;
  p.timing.stall_rate_per_s = 0.5, p.timing.stall_s = {0.2, 0.3};
  const auto crane = bc::parse_crane_config("[units]\n1 = 11\n2 = 12\n3 = 13\n4 = 14\n5 = 15\n6 = 16\n", "t");
  const auto hw = bs::draw_hardware(p, crane, 4);
  const bc::Kinematics k;
  bs::Scene scene(k, p, still(p, k, 10.0), 4);
  bs::RecordingGenerator gen(p, hw, scene, 4, 0.0, 10.0, 0);
  std::map<uint32_t, std::vector<boomsense::protocol::RecordingRow>> by;
  boomsense::protocol::RecordingRow row;
  while (gen.next(row)) by[row.frame.serial].push_back(row);
  int stalls = 0;
  for (const auto& [serial, rows] : by) {
    EXPECT_NEAR(static_cast<double>(rows.size()), 10000.0, 2.0);  // nothing lost
    for (size_t i = 1; i + 5 < rows.size(); ++i) {
      if (rows[i].recv_time_us - rows[i - 1].recv_time_us > 150000) {
        ++stalls;
        // The frames behind it come in a rush.
        EXPECT_LT(rows[i + 5].recv_time_us - rows[i].recv_time_us, 2000);
      }
    }
  }
  EXPECT_GE(stalls, 2);
}

// --- ECU and CAN bus --------------------------------------------------------

namespace {
struct Decoded {
  double t_s;
  std::array<double, 4> q;
};
Decoded decode(const bs::CanFrame& f) {
  Decoded d{f.t_s, {}};
  auto byte = [&](size_t i) { return static_cast<uint16_t>(std::stoul(f.frame.substr(9 + 2 * i, 2), nullptr, 16)); };
  for (size_t j = 0; j < 4; ++j) {
    const auto v = static_cast<uint16_t>(byte(2 * j) | (byte(2 * j + 1) << 8));
    d.q[j] = j < 3 ? static_cast<int16_t>(v) * 1e-4 : v * 1e-3;
  }
  return d;
}
}  // namespace

TEST(Ecu, GivenStillCraneThenErrorsHaveTheDrawnOffsetAndNoiseAndOtherDevicesShareTheBus) {
  bs::SimParams p;
  p.can.dropout_rate_per_s = 0;
  const auto e = bs::draw_crane_instance(p, 5).ecu;
  const std::array<double, 4> truth{0.3, 0.25, -1.9, 2.4};
  bs::CanTraffic bus(
      p.can, e, [&](double) { return truth; }, 9);
  std::array<double, 4> sum{}, sum2{};
  int n = 0;
  std::map<std::string, int> ids;
  for (bs::CanFrame f = bus.next(); f.t_s < 30.0; f = bus.next()) {
    ++ids[f.frame.substr(0, 8)];
    if (f.frame.rfind("0CFF1080#", 0) != 0) continue;
    const auto d = decode(f);
    for (size_t j = 0; j < 4; ++j) {
      const double err = d.q[j] - truth[j] * (1 + e.scale[j]);
      sum[j] += err, sum2[j] += err * err;
    }
    ++n;
  }
  EXPECT_NEAR(n, 3000, 3);
  for (size_t j = 0; j < 3; ++j) {
    const double mean = sum[j] / n, sd = std::sqrt(sum2[j] / n - mean * mean);
    EXPECT_NEAR(mean, e.offset[j], 0.003 * kDeg) << "joint " << j + 1;
    // Sensor noise plus the ECU's and the encoding's quantisation.
    const double res = p.can.angle_resolution_deg * kDeg;
    EXPECT_NEAR(sd, std::sqrt(std::pow(p.can.angle_noise_deg * kDeg, 2) + res * res / 12),
                0.15 * p.can.angle_noise_deg * kDeg);
  }
  EXPECT_NEAR(sum[3] / n, e.offset[3], 0.0003);
  EXPECT_GT(std::abs(e.offset[1]), 0.0);
  // The other devices on the bus: same PGN from another source address, the
  // engine, a transport-protocol broadcast, address claims.
  EXPECT_GT(ids["0CFF1081"], 500);
  EXPECT_GT(ids["0CF00400"], 200);
  EXPECT_GE(ids["1CECFF80"], 25);
  EXPECT_EQ(ids["1CEBFF80"], 2 * ids["1CECFF80"]);
  EXPECT_EQ(ids["18EEFF80"], 1);
}

TEST(Ecu, GivenConstantRateSlewThenTheEcuLagsByItsFilterAndDelay) {
  bs::SimParams p;
  p.can.dropout_rate_per_s = 0, p.can.angle_noise_deg = 0.001, p.can.angle_resolution_deg = 0;
  auto e = bs::draw_crane_instance(p, 6).ecu;
  e.offset = {}, e.scale = {};
  const double rate = 10 * kDeg;
  bs::CanTraffic bus(
      p.can, e,
      [&](double t) {
        return std::array<double, 4>{rate * t, 0.2, -1.8, 2.0};
      },
      3);
  double lag = 0;
  int n = 0;
  for (bs::CanFrame f = bus.next(); f.t_s < 15.0; f = bus.next()) {  // 150 deg: inside the int16 encoding
    if (f.frame.rfind("0CFF1080#", 0) != 0 || f.t_s < 2.0) continue;
    lag += f.t_s - decode(f).q[0] / rate;  // how long ago the truth had the sent value
    ++n;
  }
  lag /= n;
  // A first-order low-pass lags a ramp by its time constant; then the ECU's
  // delay, the bus and the adapter (latency + half the jitter).
  EXPECT_NEAR(lag, e.filter_time_constant_s + e.processing_delay_s + p.can.latency_s + p.can.jitter_s / 2, 1.5e-3);
  EXPECT_GT(lag, 0.005);
}

// --- the running tractor ----------------------------------------------------

TEST(Engine, GivenRunningTractorThenChassisCarriesEngineOrdersAndThePumpRipplesMoreWhileJointsMove) {
  bs::SimParams p;
  p.engine.rpm_wander = 0;  // a steady 1500 rpm: orders at 25, 50, 100 Hz, the pump at 225 Hz
  const bc::Kinematics k;
  auto prog = still(p, k, 20.0);
  const double q1 = p.motion.initial[0] * kDeg;
  prog.joints[0].add(bs::Move{10.0, 8.0, 1.0, q1, q1 + 60 * kDeg});  // a slew draws flow
  bs::Scene scene(k, p, prog, 1);
  // Amplitude of a line at f over [t0, t0 + 2 s] (single-bin DFT, 10 kHz).
  auto line = [&](int unit, double f, double t0) {
    std::complex<double> acc = 0;
    int n = 0;
    const Vector3d dir = scene.instance().engine.direction_base[static_cast<size_t>(unit - 1)];
    for (double t = t0; t < t0 + 2.0; t += 1e-4, ++n) {
      acc += scene.engine_vibration_base(unit, t).dot(dir) * std::polar(1.0, -2 * kPi * f * t);
    }
    return 2.0 * std::abs(acc) / n;
  };
  const auto& e = scene.instance().engine;
  const auto& w = p.engine.order_weights;
  const double A = std::sqrt(2.0) * e.chassis_rms_mps2 / std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  EXPECT_NEAR(line(6, 50.0, 2.0), A * w[1], 0.02 * A);  // the firing order at unit 6 (the chassis)
  EXPECT_NEAR(line(6, 25.0, 2.0), A * w[0], 0.02 * A);
  EXPECT_LT(line(6, 37.0, 2.0), 0.02 * A);            // nothing between the lines
  EXPECT_LT(line(3, 50.0, 2.0), line(6, 50.0, 2.0));  // less on the boom, past the slew bearing
  EXPECT_GT(line(3, 50.0, 2.0), 0.0);
  // The pump's ripple (9 x 25 Hz): larger while the slew runs than standing by.
  EXPECT_GT(line(5, 225.0, 12.0), 2.0 * line(5, 225.0, 2.0));
  // In the sensor frame: a still unit's |f| is g plus this vibration only.
  p.engine.enabled = 0;
  bs::Scene quiet(k, p, prog, 1);
  const Vector3d diff = vec(scene.sample(6, 3.0).specific_force_mps2) - vec(quiet.sample(6, 3.0).specific_force_mps2);
  EXPECT_NEAR(diff.norm(), scene.engine_vibration_base(6, 3.0).norm(), 1e-9);
}

// --- programmes -------------------------------------------------------------

TEST(Programme, GivenSeedsThenEachDriveIsItsOwnWithConstantRateSlewsAndPauses) {
  const bs::SimParams p;
  const bc::Kinematics k;
  const auto a = bs::build_programme(bs::ProgrammeKind::kDrive, p, k, 11, 140.0);
  const auto b = bs::build_programme(bs::ProgrammeKind::kDrive, p, k, 12, 140.0);
  const auto a2 = bs::build_programme(bs::ProgrammeKind::kDrive, p, k, 11, 140.0);
  EXPECT_NE(a.joints[1].moves().size() + 1000 * a.joints[0].moves().size(),
            b.joints[1].moves().size() + 1000 * b.joints[0].moves().size());
  EXPECT_EQ(a.joints[0].at(50.0).q, a2.joints[0].at(50.0).q);
  EXPECT_NE(a.joints[0].at(50.0).q, b.joints[0].at(50.0).q);
  for (const auto* prog : {&a, &b}) {
    // Constant-rate slews: |q1'| > 5.7 deg/s and constant for >= 2 s.
    std::set<int> rates;
    int slews = 0, pauses = 0;
    double run = 0, still_run = 0, last_rate = 0;
    for (double t = 0; t < 140.0; t += 0.01) {
      const double r = prog->joints[0].at(t).qd;
      bool all_still = true;
      for (const auto& j : prog->joints) all_still &= std::abs(j.at(t).qd) < 1e-9;
      still_run = all_still ? still_run + 0.01 : 0.0;
      if (std::abs(still_run - 2.0) < 0.005) ++pauses;
      if (std::abs(r) > 0.1 && std::abs(r - last_rate) < 1e-9) {
        run += 0.01;
        if (std::abs(run - 2.0) < 0.005) {
          ++slews;
          rates.insert(static_cast<int>(std::round(r / kDeg)));
        }
      } else {
        run = 0;
      }
      last_rate = r;
    }
    EXPECT_GE(slews, 3);
    EXPECT_GE(rates.size(), 2u);
    EXPECT_GE(pauses, 3);
  }
}

TEST(Programme, GivenStrikeSessionThenAllFiveSpansAreStruckSomeWhileMovingWithBaitsAndMarkers) {
  const bs::SimParams p;
  const bc::Kinematics k;
  const auto prog = bs::build_programme(bs::ProgrammeKind::kImpacts, p, k, 21, 0.0);
  bs::Scene scene(k, p, prog, 21);
  std::set<int> spans;
  std::map<std::string, int> kinds;
  std::set<long> q4s;
  int moving = 0;
  for (const auto& it : scene.impacts()) {
    ++kinds[it.impact.kind];
    if (it.impact.kind != "boom-strike") continue;
    spans.insert(it.span);
    moving += it.moving ? 1 : 0;
    q4s.insert(std::lround(it.q4_m * 100));
  }
  EXPECT_EQ(spans.size(), 5u);
  EXPECT_EQ(kinds["boom-strike"], static_cast<int>(p.impacts.series * p.impacts.strikes_per_span * 5));
  EXPECT_GE(moving, 1);
  EXPECT_GE(kinds["marker"], 2);
  EXPECT_EQ(kinds["valve-slam"] + kinds["chassis-knock"],
            static_cast<int>(p.impacts.series * p.impacts.baits_per_series));
  EXPECT_GE(q4s.size(), 2u);  // each series at its own extension
  // Another seed strikes elsewhere.
  const auto other = bs::build_programme(bs::ProgrammeKind::kImpacts, p, k, 22, 0.0);
  EXPECT_NE(prog.impacts[3].arc_m, other.impacts[3].arc_m);
}
