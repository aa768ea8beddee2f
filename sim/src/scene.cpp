#include "boomsense/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "boomsense/sim/rng.hpp"

namespace boomsense::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kSwayStep_s = 1e-3;  // pendulum grid; its period is ~2 s
constexpr double kDiffStep_s = 1e-4;  // central differences of the poses
constexpr double kPivotDiffStep_s = 1e-3;

void check(int unit, double t_s) {
  if (unit < 1 || unit > 6) throw std::out_of_range("sim: unit " + std::to_string(unit) + " is not in 1..6");
  if (!(t_s >= 0.0)) throw std::out_of_range("sim: time " + std::to_string(t_s) + " s is before the session start");
}

double& joint_ref(crane::JointState& q, int joint) {
  switch (joint) {
    case 1: return q.q1_rad;
    case 2: return q.q2_rad;
    case 3: return q.q3_rad;
    default: return q.q4_m;
  }
}

// Quintic Hermite on [0, 1] from value, slope and curvature at both ends (C2).
double hermite5(double p0, double v0, double a0, double p1, double v1, double a1, double h, double u) {
  const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
  const double h0 = 1 - 10 * u3 + 15 * u4 - 6 * u5;
  const double h1 = u - 6 * u3 + 8 * u4 - 3 * u5;
  const double h2 = (u2 - 3 * u3 + 3 * u4 - u5) / 2;
  const double h3 = 10 * u3 - 15 * u4 + 6 * u5;
  const double h4 = -4 * u3 + 7 * u4 - 3 * u5;
  const double h5 = (u3 - 2 * u4 + u5) / 2;
  return h0 * p0 + h1 * v0 * h + h2 * a0 * h * h + h3 * p1 + h4 * v1 * h + h5 * a1 * h * h;
}

}  // namespace

Scene::Scene(crane::Kinematics kinematics, const SimParams& params, Programme programme, uint64_t seed)
    : kinematics_(std::move(kinematics)), params_(params), programme_(std::move(programme)) {
  Rng rng(stream_seed(seed, 2000));
  const auto& th = params_.thermal;
  for (auto& t : thermal_) {
    const double heat = rng.uniform(th.self_heating_min_degC, th.self_heating_max_degC);
    t.settle_degC = th.ambient_degC + heat;
    t.start_degC = th.ambient_degC + rng.uniform(0.0, 1.0) * heat;  // powered a while already
    t.time_constant_s = rng.uniform(th.time_constant_min_s, th.time_constant_max_s);
  }
  instance_ = draw_crane_instance(params_, params_.session.hardware_seed);
  for (size_t u = 0; u < 6; ++u) mount_[u] = instance_.mounting[u].transform();
  for (size_t j = 0; j < 4; ++j) {
    compliance_[j] = JointCompliance(programme_.joints[j], instance_.hydraulics[j].frequency_hz,
                                     instance_.hydraulics[j].damping_ratio);
  }
  for (const auto& j : programme_.jolts) max_jolt_s_ = std::max(max_jolt_s_, 12.0 * j.decay_s);

  // How much of the chassis' engine vibration and of the pump's ripple (at
  // the column's foot) reaches each unit: the waves' attenuation and joint
  // crossings, at the programme's start pose.
  {
    const auto q0 = tracks(0.0);
    const auto s0 = true_unit_arcs(q0);
    const auto line = kinematics_.centre_line(q0);
    std::vector<double> arc(line.size(), 0.0);
    for (size_t i = 1; i < line.size(); ++i) arc[i] = arc[i - 1] + (line[i] - line[i - 1]).norm();
    const std::array<double, 4> joints{arc[1], arc[3], arc[4], arc[6]};
    const std::array<size_t, 4> which{kToolPivot, kElbow, kLiftJoint, kSlewBearing};
    auto reach = [&](double from, double to) {
      double f = std::exp(-std::abs(to - from) / instance_.waves.attenuation_length_m);
      for (size_t k = 0; k < joints.size(); ++k) {
        if ((joints[k] - from) * (joints[k] - to) < 0.0) f *= instance_.waves.joint_transmission[which[k]];
      }
      return f;
    };
    for (size_t u = 0; u < 6; ++u) {
      engine_gain_[u] = u == 5 ? 1.0 : reach(s0[5] + 1e-6, s0[u]) * params_.waves.unit_gain[u];
      pump_gain_[u] = reach(arc[6] - 1e-6, s0[u]) * (u == 5 ? 1.0 : params_.waves.unit_gain[u]);
    }
  }

  Rng wave_rng(stream_seed(seed, 2100));
  for (const auto& imp : programme_.impacts) {
    ImpactTruth truth;
    truth.impact = imp;
    const auto q = tracks(imp.t_s);
    const auto s = true_unit_arcs(q);
    truth.span = 5;
    for (int k = 1; k <= 5; ++k) {
      if (imp.arc_m <= s[static_cast<size_t>(k)] || k == 5) {
        truth.span = k;
        const double s0 = s[static_cast<size_t>(k - 1)], s1 = s[static_cast<size_t>(k)];
        truth.position = s1 > s0 ? std::clamp((imp.arc_m - s0) / (s1 - s0), 0.0, 1.0) : 0.0;
        break;
      }
    }
    truth.q4_m = q.q4_m;
    for (size_t j = 0; j < 5; ++j) {
      const double qd = std::abs(programme_.joints[j].at(imp.t_s).qd);
      if (j == 3 ? qd > 0.002 : qd > 0.2 * kDeg) truth.moving = true;
    }
    // Where waves cross joints: the centre line's points (crane::Kinematics
    // order: unit 1, pivot, elbow offset end, O3, O2, column top, base, unit 6).
    const auto line = kinematics_.centre_line(q);
    std::vector<double> arc(line.size(), 0.0);
    for (size_t i = 1; i < line.size(); ++i) arc[i] = arc[i - 1] + (line[i] - line[i - 1]).norm();
    WaveGeometry geo;
    geo.unit_arc_m = s;
    geo.joint_arc_m[kToolPivot] = arc[1];
    geo.joint_arc_m[kTelescopePads] = std::max(arc[1], arc[2] - params_.waves.telescope_housing_m);
    geo.joint_arc_m[kElbow] = arc[3];
    geo.joint_arc_m[kLiftJoint] = arc[4];
    geo.joint_arc_m[kSlewBearing] = arc[6];
    WaveSource src;
    src.t_s = imp.t_s;
    src.arc_m = imp.arc_m;
    src.peak_mps2 = imp.peak_mps2;
    src.contact_s = imp.contact_s;
    src.direction_base = Eigen::Vector3d(imp.direction_base[0], imp.direction_base[1], imp.direction_base[2]);
    waves_.emplace_back(src, instance_.waves, params_.waves, geo, wave_rng);
    const ImpactWaves& w = waves_.back();
    for (int u = 1; u <= 6; ++u) {
      truth.arrival[static_cast<size_t>(u - 1)] = ImpactArrival{w.onset_s(u), w.amplitude_mps2(u), w.distance_m(u)};
    }
    max_ring_s_ = std::max(max_ring_s_, w.end_s() - imp.t_s);
    impacts_.push_back(truth);
  }
}

crane::JointState Scene::commanded(double t_s) const {
  crane::JointState q;
  q.q1_rad = programme_.joints[0].at(t_s).q;
  q.q2_rad = programme_.joints[1].at(t_s).q;
  q.q3_rad = programme_.joints[2].at(t_s).q;
  q.q4_m = programme_.joints[3].at(t_s).q;
  q.q5_rad = programme_.joints[4].at(t_s).q;
  return q;
}

crane::JointState Scene::tracks(double t_s) const {
  crane::JointState q = commanded(t_s);
  // Hydraulic compliance around the commanded track (hydraulics.hpp).
  q.q1_rad += compliance_[0].at(t_s);
  q.q2_rad += compliance_[1].at(t_s);
  q.q3_rad += compliance_[2].at(t_s);
  q.q4_m += compliance_[3].at(t_s);
  // Rigid-body jolts: A e^{-tau/decay} (1 - cos(2 pi f tau)), tau >= 0.
  const auto& jolts = programme_.jolts;
  auto it = std::lower_bound(jolts.begin(), jolts.end(), t_s - max_jolt_s_,
                             [](const Jolt& j, double t) { return j.t0_s < t; });
  for (; it != jolts.end() && it->t0_s <= t_s; ++it) {
    const double tau = t_s - it->t0_s;
    joint_ref(q, it->joint) +=
        it->amplitude * std::exp(-tau / it->decay_s) * (1.0 - std::cos(2.0 * kPi * it->frequency_hz * tau));
  }
  return q;
}

std::array<double, 6> Scene::true_unit_arcs(const crane::JointState& q) const {
  // The nearest point of the centre line to each true unit position.
  const auto line = kinematics_.centre_line(q);
  std::array<double, 6> out{};
  for (int u = 2; u <= 6; ++u) {
    const Eigen::Vector3d p = base_from_unit(u, q, false).translation();
    double best = std::numeric_limits<double>::infinity(), best_arc = 0.0, arc = 0.0;
    for (size_t i = 0; i + 1 < line.size(); ++i) {
      const Eigen::Vector3d d = line[i + 1] - line[i];
      const double len = d.norm();
      const double x = len > 0 ? std::clamp((p - line[i]).dot(d) / (len * len), 0.0, 1.0) : 0.0;
      const double dist = (line[i] + x * d - p).norm();
      if (dist < best - 1e-12) {
        best = dist;
        best_arc = arc + x * len;
      }
      arc += len;
    }
    out[static_cast<size_t>(u - 1)] = best_arc;
  }
  return out;
}

std::array<double, 2> Scene::chassis_tilt(const crane::JointState& q) const {
  return tilt_from_tip(kinematics_.tip(q).translation());
}

std::array<double, 2> Scene::tilt_from_tip(const Eigen::Vector3d& tip_m) const {
  // Quasi-static: the tractor leans towards the load in proportion to the reach.
  const double k = params_.chassis.tilt_per_reach_deg_per_m * kDeg;
  return {params_.chassis.roll0_deg * kDeg - k * tip_m.y(), params_.chassis.pitch0_deg * kDeg + k * tip_m.x()};
}

Eigen::Vector3d Scene::grid_tip(int64_t j) {
  // Tip positions (no sway) every half pendulum step, from t = -2 half steps.
  const auto idx = static_cast<size_t>(j + 2);
  while (tip_base_ + tip_grid_.size() <= idx) {
    const double t = (static_cast<double>(tip_base_ + tip_grid_.size()) - 2.0) * kSwayStep_s / 2.0;
    tip_grid_.push_back(kinematics_.tip(tracks(t)).translation());
  }
  return tip_grid_[idx - tip_base_];
}

void Scene::extend_pendulum(double t_s) {
  const double L = params_.tool.pendulum_length_m;
  const double zeta = params_.tool.sway_damping_ratio;
  const double g = params_.session.gravity_mps2;
  // Linearised pendulum under the effective gravity g_eff = g_base - a_pivot:
  //   x_bob'' = g_eff_x - (|g_eff_z| / L) x_bob - 2 zeta w0 x_bob'
  // with x_bob = -L sy, y_bob = L sx (crane::JointState sway convention).
  // j: time in half steps. The pivot's acceleration by central differences
  // over one step (kPivotDiffStep_s = 2 half steps).
  auto deriv = [&](int64_t j, const std::array<double, 4>& s) {
    const Eigen::Vector3d tip = grid_tip(j);
    const Eigen::Vector3d a_pivot =
        (grid_tip(j + 2) - 2.0 * tip + grid_tip(j - 2)) / (kPivotDiffStep_s * kPivotDiffStep_s);
    const auto tilt = tilt_from_tip(tip);
    const Eigen::Matrix3d R_wb =
        (Eigen::AngleAxisd(tilt[0], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(tilt[1], Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    const Eigen::Vector3d ge = R_wb.transpose() * Eigen::Vector3d(0, 0, -g) - a_pivot;
    const double G = std::abs(ge.z());
    const double w0 = std::sqrt(G / L);
    return std::array<double, 4>{s[1], ge.y() / L - G / L * s[0] - 2 * zeta * w0 * s[1], s[3],
                                 -ge.x() / L - G / L * s[2] - 2 * zeta * w0 * s[3]};
  };
  auto store = [&](int64_t j, const std::array<double, 4>& s) {
    const auto d = deriv(j, s);
    sway_.push_back({s[0], s[1], d[1], s[2], s[3], d[3]});
  };
  // Only a window of the grid is kept (memory stays bounded in long live
  // runs); asking before it integrates again from 0, with identical results.
  const auto wanted = static_cast<size_t>(std::max(0.0, t_s) / kSwayStep_s);
  if (!sway_.empty() && wanted < sway_base_) {
    sway_.clear();
    tip_grid_.clear();
    sway_base_ = 0;
    tip_base_ = 0;
    next_kick_ = 0;
  }
  if (sway_.empty()) {
    // Start at rest in equilibrium with the (tilted) gravity.
    const auto q = tracks(0.0);
    const auto tilt = chassis_tilt(q);
    const Eigen::Matrix3d R_wb =
        (Eigen::AngleAxisd(tilt[0], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(tilt[1], Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    const Eigen::Vector3d gb = R_wb.transpose() * Eigen::Vector3d(0, 0, -g);
    store(0, {gb.y() / std::abs(gb.z()), 0.0, -gb.x() / std::abs(gb.z()), 0.0});
  }
  const double h = kSwayStep_s;
  while (static_cast<double>(sway_base_ + sway_.size() - 1) * h < t_s + 2.0 * h) {
    const auto k = static_cast<int64_t>(sway_base_ + sway_.size() - 1);
    const double t = static_cast<double>(k) * h;
    const auto& b = sway_.back();
    std::array<double, 4> s{b[0], b[1], b[3], b[4]};
    // Classical RK4.
    auto add = [](const std::array<double, 4>& a, const std::array<double, 4>& dk, double f) {
      return std::array<double, 4>{a[0] + f * dk[0], a[1] + f * dk[1], a[2] + f * dk[2], a[3] + f * dk[3]};
    };
    const auto k1 = deriv(2 * k, s);
    const auto k2 = deriv(2 * k + 1, add(s, k1, h / 2));
    const auto k3 = deriv(2 * k + 1, add(s, k2, h / 2));
    const auto k4 = deriv(2 * k + 2, add(s, k3, h));
    for (size_t i = 0; i < 4; ++i) s[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    // Tool contacts: ground stops the swing; a push gives the bob a velocity.
    while (next_kick_ < impacts_.size() && impacts_[next_kick_].impact.t_s <= t + h) {
      const Impact& imp = impacts_[next_kick_].impact;
      if (imp.t_s > t && imp.arc_m < 0.3) {
        if (imp.ground) {
          s[1] *= 0.2;
          s[3] *= 0.2;
        } else {
          const double dv = imp.peak_mps2 * 0.005;  // ~5 ms contact
          s[1] += dv * imp.direction_base[1] / L;
          s[3] -= dv * imp.direction_base[0] / L;
        }
      }
      ++next_kick_;
    }
    store(2 * k + 2, s);
  }
  if (sway_.size() > 2 * sway_keep_points_) {
    const size_t drop = sway_.size() - sway_keep_points_;
    sway_.erase(sway_.begin(), sway_.begin() + static_cast<std::ptrdiff_t>(drop));
    sway_base_ += drop;
    // Tips are needed from half step 2 * (first step) - 2, i.e. index 2 * base.
    const size_t tip_drop = std::min(tip_grid_.size(), 2 * sway_base_ - tip_base_);
    tip_grid_.erase(tip_grid_.begin(), tip_grid_.begin() + static_cast<std::ptrdiff_t>(tip_drop));
    tip_base_ += tip_drop;
  }
}

crane::JointState Scene::joints(double t_s) {
  crane::JointState q = tracks(t_s);
  extend_pendulum(t_s);
  const double h = kSwayStep_s;
  const double x = std::max(0.0, t_s) / h;
  const auto k = static_cast<size_t>(x);
  const double u = x - static_cast<double>(k);
  const auto& a = sway_[k - sway_base_];
  const auto& b = sway_[k + 1 - sway_base_];
  q.sway_x_rad = hermite5(a[0], a[1], a[2], b[0], b[1], b[2], h, u);
  q.sway_y_rad = hermite5(a[3], a[4], a[5], b[3], b[4], b[5], h, u);
  return q;
}

Eigen::Isometry3d Scene::base_from_unit(int unit, const crane::JointState& q, bool deflected) const {
  const auto frames = kinematics_.tip_frames(q);
  Eigen::Isometry3d T_bu = kinematics_.unit_frame(unit, q, frames);
  if (deflected && instance_.boom.enabled && unit >= 2 && unit <= 5) {
    // The boom's bending turns the frame about the axis normal to the boom's
    // plane (deflection.hpp); the point stays.
    const BoomBending bend(instance_.boom, params_.session.gravity_mps2, frames[3].translation(),
                           frames[2].translation(), frames[1].translation(), q.q1_rad);
    T_bu.linear() =
        Eigen::AngleAxisd(bend.unit_angle_rad(unit, T_bu.translation()), bend.axis_base()).toRotationMatrix() *
        T_bu.linear();
  }
  // The clamp: rotated and offset against Table 2.
  return T_bu * mount_[static_cast<size_t>(unit - 1)];
}

BoomBending Scene::bending(double t_s) const {
  const crane::JointState q = tracks(t_s);
  const auto frames = kinematics_.tip_frames(q);
  return BoomBending(instance_.boom, params_.session.gravity_mps2, frames[3].translation(), frames[2].translation(),
                     frames[1].translation(), q.q1_rad);
}

Eigen::Isometry3d Scene::world_from_base(const crane::JointState& q) const {
  const auto tilt = chassis_tilt(q);
  Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
  T_wb.linear() =
      (Eigen::AngleAxisd(tilt[0], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(tilt[1], Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  return T_wb;
}

Eigen::Isometry3d Scene::world_from_unit(int unit, double t_s) {
  const crane::JointState q = unit == 1 ? joints(t_s) : tracks(t_s);
  return world_from_base(q) * base_from_unit(unit, q, true);
}

Eigen::Isometry3d Scene::rigid_world_from_unit(int unit, double t_s) {
  const crane::JointState q = unit == 1 ? joints(t_s) : tracks(t_s);
  return world_from_base(q) * kinematics_.unit_frame(unit, q);
}

SensorTruth Scene::sample(int unit, double t_s) {
  check(unit, t_s);
  const double h = kDiffStep_s;
  const Eigen::Isometry3d Tm = world_from_unit(unit, t_s - h);
  const Eigen::Isometry3d T0 = world_from_unit(unit, t_s);
  const Eigen::Isometry3d Tp = world_from_unit(unit, t_s + h);
  const Eigen::Matrix3d R0 = T0.linear();
  // Acceleration of the mounting point by central differences (O(h^2)); the
  // centripetal and tangential terms are in it.
  const Eigen::Vector3d a_w = (Tp.translation() - 2.0 * T0.translation() + Tm.translation()) / (h * h);
  // f = R^T (a - g), g = (0, 0, -9.81) in the world (INTERFACES section 5: a
  // still accelerometer reads the vector pointing away from the Earth).
  const Eigen::Vector3d f = R0.transpose() * (a_w + Eigen::Vector3d(0, 0, params_.session.gravity_mps2));
  // Body rate from R^T R' = [w]x.
  const Eigen::Matrix3d W = R0.transpose() * (Tp.linear() - Tm.linear()) / (2.0 * h);
  SensorTruth out;
  out.specific_force_mps2 = {f.x(), f.y(), f.z()};
  out.angular_rate_radps = {(W(2, 1) - W(1, 2)) / 2.0, (W(0, 2) - W(2, 0)) / 2.0, (W(1, 0) - W(0, 1)) / 2.0};
  out.die_temp_degC = thermal_[static_cast<size_t>(unit - 1)].at(t_s);
  if (vibration_ && !impacts_.empty()) add_vibration(unit, t_s, T0, out);
  if (instance_.engine.enabled) add_engine(unit, t_s, T0, out);
  return out;
}

Eigen::Vector3d Scene::engine_vibration_base(int unit, double t) const {
  const auto& e = instance_.engine;
  const auto& ep = params_.engine;
  if (!e.enabled) return Eigen::Vector3d::Zero();
  // Shaft revolutions: rpm(t) = rpm0 + W sin(2 pi t / P), integrated.
  const double P = ep.rpm_wander_period_s;
  const double revs = (ep.rpm * t + ep.rpm_wander * P / (2.0 * kPi) * (1.0 - std::cos(2.0 * kPi * t / P))) / 60.0;
  const auto& w = ep.order_weights;
  const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  const double A = std::sqrt(2.0) * e.chassis_rms_mps2 / (norm > 0 ? norm : 1.0);
  double a =
      A * (w[0] * std::sin(2.0 * kPi * revs + e.phase_rad[0]) + w[1] * std::sin(4.0 * kPi * revs + e.phase_rad[1]) +
           w[2] * std::sin(8.0 * kPi * revs + e.phase_rad[2]));
  a *= engine_gain_[static_cast<size_t>(unit - 1)];
  // The pump's ripple grows with the flow the moving joints draw.
  double rate_degps = 0.0;
  for (size_t j = 0; j < 3; ++j) rate_degps += std::abs(programme_.joints[j].at(t).qd) / kDeg;
  rate_degps += std::abs(programme_.joints[3].at(t).qd) / 0.025;  // 0.25 m/s of extension ~ 10 deg/s of flow
  const double flow = std::min(1.0, rate_degps / ep.pump_full_flow_degps);
  const double pump = std::sqrt(2.0) * e.pump_rms_mps2 * (ep.pump_idle_share + (1.0 - ep.pump_idle_share) * flow) *
                      std::sin(2.0 * kPi * ep.pump_pistons * revs + e.phase_rad[3]);
  a += pump * pump_gain_[static_cast<size_t>(unit - 1)];
  return e.direction_base[static_cast<size_t>(unit - 1)] * a;
}

void Scene::add_engine(int unit, double t_s, const Eigen::Isometry3d& T_world_unit, SensorTruth& out) const {
  // The direction is a random one per unit: taken in the world frame (the
  // base is tilted by less than a degree against it).
  const Eigen::Vector3d f = T_world_unit.linear().transpose() * engine_vibration_base(unit, t_s);
  for (int i = 0; i < 3; ++i) out.specific_force_mps2[static_cast<size_t>(i)] += f[i];
}

void Scene::add_vibration(int unit, double t_s, const Eigen::Isometry3d& T_world_unit, SensorTruth& out) const {
  auto it = std::lower_bound(impacts_.begin(), impacts_.end(), t_s - max_ring_s_,
                             [](const ImpactTruth& i, double t) { return i.impact.t_s < t; });
  Eigen::Matrix3d R_base_unit;
  bool have_rotation = false;
  for (; it != impacts_.end() && it->impact.t_s <= t_s; ++it) {
    const ImpactWaves& w = waves_[static_cast<size_t>(it - impacts_.begin())];
    if (t_s <= w.onset_s(unit) || t_s > w.end_s(unit)) continue;
    double accel = 0.0, rate = 0.0;
    w.at(unit, t_s, accel, rate);
    if (accel == 0.0 && rate == 0.0) continue;
    if (!have_rotation) {
      const auto tilt = chassis_tilt(tracks(t_s));
      const Eigen::Matrix3d R_wb =
          (Eigen::AngleAxisd(tilt[0], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(tilt[1], Eigen::Vector3d::UnitY()))
              .toRotationMatrix();
      R_base_unit = R_wb.transpose() * T_world_unit.linear();
      have_rotation = true;
    }
    const Eigen::Vector3d f = R_base_unit.transpose() * w.direction(unit) * accel;
    const Eigen::Vector3d r = R_base_unit.transpose() * w.axis(unit) * rate;
    for (int i = 0; i < 3; ++i) {
      out.specific_force_mps2[static_cast<size_t>(i)] += f[i];
      out.angular_rate_radps[static_cast<size_t>(i)] += r[i];
    }
  }
}

StillSource::StillSource(std::array<Eigen::Matrix3d, 6> R_world_unit, std::array<ThermalModel, 6> thermal,
                         double gravity_mps2)
    : R_world_unit_(R_world_unit.begin(), R_world_unit.end()),
      thermal_(thermal.begin(), thermal.end()),
      gravity_mps2_(gravity_mps2) {}

StillSource::StillSource(std::vector<Eigen::Matrix3d> R_world_unit, std::vector<ThermalModel> thermal,
                         double gravity_mps2)
    : R_world_unit_(std::move(R_world_unit)), thermal_(std::move(thermal)), gravity_mps2_(gravity_mps2) {
  if (thermal_.size() != R_world_unit_.size()) throw std::invalid_argument("StillSource: one thermal model per unit");
}

SensorTruth StillSource::sample(int unit, double t_s) {
  if (unit < 1 || static_cast<size_t>(unit) > R_world_unit_.size()) {
    throw std::out_of_range("sim: unit " + std::to_string(unit) + " is not in the fixture");
  }
  if (!(t_s >= 0.0)) throw std::out_of_range("sim: time " + std::to_string(t_s) + " s is before the session start");
  const auto u = static_cast<size_t>(unit - 1);
  const Eigen::Vector3d f = R_world_unit_[u].transpose() * Eigen::Vector3d(0, 0, gravity_mps2_);
  SensorTruth out;
  out.specific_force_mps2 = {f.x(), f.y(), f.z()};
  out.angular_rate_radps = {0.0, 0.0, 0.0};  // Earth rate (7.3e-5 rad/s) is below one LSB
  out.die_temp_degC = thermal_[u].at(t_s);
  return out;
}

}  // namespace boomsense::sim
