// One simulated crane: everything about it that the design document's tables
// do not say and a real crane has, drawn once from the hardware seed
// (SessionParams::hardware_seed), so every session of that crane shares it.
// docs/simulator.md gives each phenomenon's model and source.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Geometry>

#include "boomsense/sim/params.hpp"

namespace boomsense::sim {

// A unit's clamp against Table 2: T_base_unit = T_base_unit(Table 2) * T_mount,
// T_mount = [R(angles), offset]. R = Rz(angles[2]) Ry(angles[1]) Rx(angles[0]).
struct UnitMounting {
  std::array<double, 3> angles_rad{};
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  // in the Table 2 frame
  Eigen::Isometry3d transform() const;
};

// Masses and stiffnesses of the boom (deflection.hpp uses them).
struct BoomStructure {
  bool enabled = false;
  double inner_mass_kg_per_m = 0.0;
  double outer_mass_kg_per_m = 0.0;
  double inner_ei_nm2 = 1.0;
  double outer_ei_nm2 = 1.0;
  double tool_mass_kg = 0.0;
  double column_stiffness_nm_per_rad = 1.0;
  double telescope_play_rad = 0.0;
  double telescope_play_moment_nm = 1.0;
};

// Oil-column compliance of one joint; frequency 0 = rigid.
struct JointHydraulics {
  double frequency_hz = 0.0;
  double damping_ratio = 0.1;
};

// The paths structure-borne waves take (waves.hpp uses them).
enum WaveJoint : size_t { kToolPivot = 0, kTelescopePads = 1, kElbow = 2, kLiftJoint = 3, kSlewBearing = 4 };
struct WavePath {
  double kappa_m_per_sqrt_s = 15.0;
  double attenuation_length_m = 4.0;
  double loss_factor = 0.03;
  std::array<double, 5> joint_transmission{1, 1, 1, 1, 1};  // indexed by WaveJoint
  std::array<double, 6> mount_frequency_hz{};
  std::array<double, 6> mount_damping_ratio{};
};

// The ECU's measurement of the joints (q1..q4): value = offset + (1 + scale) *
// lowpass(q)(t - delay) + noise, then quantised.
struct EcuErrors {
  std::array<double, 4> offset{};  // rad, rad, rad, m
  std::array<double, 4> scale{};
  double filter_time_constant_s = 0.0;
  double processing_delay_s = 0.0;
  double crystal_ppm = 0.0;
};

// The running tractor's vibration (scene.cpp adds it): engine orders 1, 2, 4
// and the pump's ripple, per crane their strengths, phases and each unit's
// direction of motion (base frame).
struct EngineVibration {
  bool enabled = false;
  double chassis_rms_mps2 = 0.0;
  double pump_rms_mps2 = 0.0;
  std::array<double, 4> phase_rad{};  // orders 1, 2, 4, pump
  std::array<Eigen::Vector3d, 6> direction_base;
};

struct CraneInstance {
  std::array<UnitMounting, 6> mounting;
  BoomStructure boom;
  std::array<JointHydraulics, 4> hydraulics;  // q1..q4
  WavePath waves;
  EngineVibration engine;
  EcuErrors ecu;
};

CraneInstance draw_crane_instance(const SimParams& params, uint64_t hardware_seed);

}  // namespace boomsense::sim
