// The simulated crane in motion: joint states (scripted tracks + rigid-body
// jolts + the tool's damped pendulum), chassis tilt on its tyres, and each
// unit's true specific force, angular rate and die temperature.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include <Eigen/Geometry>

#include "boomsense/crane/kinematics.hpp"
#include "boomsense/sim/crane_instance.hpp"
#include "boomsense/sim/deflection.hpp"
#include "boomsense/sim/hydraulics.hpp"
#include "boomsense/sim/imu_model.hpp"
#include "boomsense/sim/motion_source.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/programme.hpp"
#include "boomsense/sim/waves.hpp"

namespace boomsense::sim {

// An impact as each unit sees it (computed once, at the strike's pose).
struct ImpactArrival {
  double arrival_s = 0.0;       // first arrival: t_strike + d / c_g(highest component)
  double amplitude_mps2 = 0.0;  // peak e^{-d/attenuation} prod(joints crossed) gain_unit, before the mount
  double distance_m = 0.0;      // along the centre line
};

struct ImpactTruth {
  Impact impact;
  int span = 1;           // 1..5 (INTERFACES section 4), between the TRUE unit positions
  double position = 0.0;  // 0 at unit span, 1 at unit span+1
  double q4_m = 0.0;      // extension at the strike
  bool moving = false;    // a joint was moving (commanded rate above 0.2 deg/s or 2 mm/s)
  std::array<ImpactArrival, 6> arrival;
};

class Scene final : public UnitMotionSource {
 public:
  // `programme` must outlive nothing: it is copied. seed draws the units'
  // thermal parameters and the per-event wave details; the crane instance
  // (mounting, boom, hydraulics, wave paths) comes from
  // params.session.hardware_seed. `kinematics` is the crane's nominal
  // geometry (Tables 1 and 2); the true units sit where the instance's
  // mounting puts them.
  Scene(crane::Kinematics kinematics, const SimParams& params, Programme programme, uint64_t seed);

  SensorTruth sample(int unit, double t_s) override;

  // Full joint state (tracks + hydraulic compliance + jolts + sway) at true time t_s.
  crane::JointState joints(double t_s);
  // The same without the tool's sway (cheaper; what the ECU measures).
  crane::JointState joint_tracks(double t_s) const { return tracks(t_s); }
  // The commanded joints alone (no compliance, no jolts).
  crane::JointState commanded(double t_s) const;
  // Chassis roll and pitch (rad): R_world_base = Rx(roll) Ry(pitch).
  std::array<double, 2> chassis_tilt(const crane::JointState& q) const;
  // The chassis' frame in the world at joints q: its tilt alone.
  Eigen::Isometry3d world_from_base(const crane::JointState& q) const;
  // The unit's true frame: rigid chain, boom deflection, mounting.
  Eigen::Isometry3d world_from_unit(int unit, double t_s);
  // The rigid Table 1/2 frame at the same joints (no deflection, no mounting).
  Eigen::Isometry3d rigid_world_from_unit(int unit, double t_s);
  BoomBending bending(double t_s) const;
  const CraneInstance& instance() const { return instance_; }
  const JointCompliance& compliance(int joint) const { return compliance_[static_cast<size_t>(joint - 1)]; }
  const ImpactWaves& waves(size_t impact_index) const { return waves_[impact_index]; }
  // True arc positions of units 1..6 along the centre line at joints q.
  std::array<double, 6> true_unit_arcs(const crane::JointState& q) const;

  const Programme& programme() const { return programme_; }
  const std::vector<ImpactTruth>& impacts() const { return impacts_; }
  const crane::Kinematics& kinematics() const { return kinematics_; }
  const ThermalModel& thermal(int unit) const { return thermal_[static_cast<size_t>(unit - 1)]; }
  // Without the strikes' waves (tests compare the two); the engine's
  // vibration has its own switch, engine.enabled.
  void set_vibration_enabled(bool on) { vibration_ = on; }
  // The engine's and pump's vibration at unit 1..6 (m/s^2, along the unit's
  // drawn direction, taken in the world frame).
  Eigen::Vector3d engine_vibration_base(int unit, double t_s) const;
  // How much of the tool pendulum's grid is kept behind the newest query
  // (default 120 s); earlier queries integrate again from 0.
  void set_sway_window_s(double seconds) { sway_keep_points_ = static_cast<size_t>(std::max(1.0, seconds * 1000.0)); }

 private:
  crane::JointState tracks(double t_s) const;  // no sway
  Eigen::Isometry3d base_from_unit(int unit, const crane::JointState& q, bool deflected) const;
  void extend_pendulum(double t_s);
  std::array<double, 2> tilt_from_tip(const Eigen::Vector3d& tip_m) const;
  Eigen::Vector3d grid_tip(int64_t half_step);
  void add_vibration(int unit, double t_s, const Eigen::Isometry3d& T_world_unit, SensorTruth& out) const;
  void add_engine(int unit, double t_s, const Eigen::Isometry3d& T_world_unit, SensorTruth& out) const;

  crane::Kinematics kinematics_;
  SimParams params_;
  Programme programme_;
  std::array<ThermalModel, 6> thermal_;
  CraneInstance instance_;
  std::array<Eigen::Isometry3d, 6> mount_;  // instance_.mounting[u].transform(), once
  std::array<JointCompliance, 4> compliance_;
  std::vector<ImpactTruth> impacts_;
  std::vector<ImpactWaves> waves_;                     // one per impact
  std::array<double, 6> engine_gain_{}, pump_gain_{};  // chassis and pump vibration reaching each unit
  bool vibration_ = true;
  double max_ring_s_ = 0.0;
  double max_jolt_s_ = 0.0;
  // Pendulum on a 1 ms grid: [sx, sx', sx'', sy, sy', sy''] per point.
  std::deque<std::array<double, 6>> sway_;  // window from grid index sway_base_
  std::deque<Eigen::Vector3d> tip_grid_;    // window from index tip_base_
  size_t sway_base_ = 0;
  size_t tip_base_ = 0;
  size_t next_kick_ = 0;
  size_t sway_keep_points_ = 120000;
};

// A unit held still in a vise (calibration sessions): fixed orientation, die
// temperature swept by its ThermalModel.
class StillSource final : public UnitMotionSource {
 public:
  StillSource(std::array<Eigen::Matrix3d, 6> R_world_unit, std::array<ThermalModel, 6> thermal, double gravity_mps2);
  // Any number of units (1..N), e.g. six and a spare.
  StillSource(std::vector<Eigen::Matrix3d> R_world_unit, std::vector<ThermalModel> thermal, double gravity_mps2);
  SensorTruth sample(int unit, double t_s) override;

 private:
  std::vector<Eigen::Matrix3d> R_world_unit_;
  std::vector<ThermalModel> thermal_;
  double gravity_mps2_;
};

}  // namespace boomsense::sim
