#include "boomsense/sim/crane_instance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "boomsense/sim/rng.hpp"

namespace boomsense::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// Stream ids of stream_seed(hardware_seed, id); independent of session.cpp's.
constexpr uint64_t kStreamMounting = 3000, kStreamBoom = 3100, kStreamHydraulics = 3200, kStreamWaves = 3300,
                   kStreamEcu = 3400, kStreamEngine = 3500;

}  // namespace

Eigen::Isometry3d UnitMounting::transform() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(angles_rad[2], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(angles_rad[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(angles_rad[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = offset_m;
  return t;
}

CraneInstance draw_crane_instance(const SimParams& p, uint64_t hardware_seed) {
  CraneInstance c;
  {
    Rng rng(stream_seed(hardware_seed, kStreamMounting));
    const auto& m = p.mounting;
    for (auto& u : c.mounting) {
      for (auto& a : u.angles_rad) {
        a = std::clamp(rng.normal(0.0, m.misalignment_sigma_deg), -m.misalignment_max_deg, m.misalignment_max_deg) *
            kDeg;
      }
      for (int k = 0; k < 3; ++k) u.offset_m[k] = rng.normal(0.0, m.position_sigma_m);
      if (!m.enabled) u = UnitMounting{};
    }
  }
  {
    Rng rng(stream_seed(hardware_seed, kStreamBoom));
    const auto& d = p.deflection;
    auto& b = c.boom;
    b.inner_mass_kg_per_m = rng.uniform(d.inner_mass_kg_per_m);
    b.outer_mass_kg_per_m = rng.uniform(d.outer_mass_kg_per_m);
    b.inner_ei_nm2 = rng.uniform(d.inner_ei_nm2);
    b.outer_ei_nm2 = rng.uniform(d.outer_ei_nm2);
    b.tool_mass_kg = rng.uniform(d.tool_mass_kg);
    b.column_stiffness_nm_per_rad = rng.uniform(d.column_stiffness_nm_per_rad);
    b.telescope_play_rad = rng.uniform(d.telescope_play_deg) * kDeg;
    b.telescope_play_moment_nm = d.telescope_play_moment_nm;
    b.enabled = d.enabled;
  }
  {
    Rng rng(stream_seed(hardware_seed, kStreamHydraulics));
    const auto& h = p.hydraulics;
    const std::array<const Range*, 4> freq{&h.slew_frequency_hz, &h.lift_frequency_hz, &h.transfer_frequency_hz,
                                           &h.extension_frequency_hz};
    for (size_t j = 0; j < 4; ++j) {
      c.hydraulics[j].frequency_hz = rng.uniform(*freq[j]);
      c.hydraulics[j].damping_ratio = rng.uniform(h.damping_ratio);
      if (!h.enabled) c.hydraulics[j].frequency_hz = 0.0;
    }
  }
  {
    Rng rng(stream_seed(hardware_seed, kStreamWaves));
    const auto& w = p.waves;
    auto& path = c.waves;
    path.kappa_m_per_sqrt_s = rng.uniform(w.flexural_kappa_m_per_sqrt_s);
    path.attenuation_length_m = rng.uniform(w.attenuation_length_m);
    path.loss_factor = rng.uniform(w.loss_factor);
    for (auto& t : path.joint_transmission) t = rng.uniform(w.joint_transmission);
    for (size_t u = 0; u < 6; ++u) {
      path.mount_frequency_hz[u] = rng.uniform(w.mount_frequency_hz);
      path.mount_damping_ratio[u] = rng.uniform(w.mount_damping_ratio);
    }
  }
  {
    Rng rng(stream_seed(hardware_seed, kStreamEngine));
    const auto& en = p.engine;
    auto& e = c.engine;
    e.enabled = en.enabled;
    e.chassis_rms_mps2 = rng.uniform(en.chassis_rms_mps2);
    e.pump_rms_mps2 = rng.uniform(en.pump_rms_mps2);
    for (auto& ph : e.phase_rad) ph = rng.uniform(0.0, 2.0 * std::numbers::pi);
    for (auto& d : e.direction_base) d = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
  }
  {
    Rng rng(stream_seed(hardware_seed, kStreamEcu));
    const auto& cp = p.can;
    auto& e = c.ecu;
    for (size_t j = 0; j < 3; ++j) e.offset[j] = rng.normal(0.0, cp.angle_offset_sigma_deg) * kDeg;
    e.offset[3] = rng.normal(0.0, cp.extension_offset_sigma_m);
    for (auto& s : e.scale) s = rng.normal(0.0, cp.scale_sigma);
    e.filter_time_constant_s = rng.uniform(cp.filter_time_constant_s);
    e.processing_delay_s = rng.uniform(cp.processing_delay_s);
    e.crystal_ppm = rng.uniform(-cp.ecu_crystal_ppm_max, cp.ecu_crystal_ppm_max);
  }
  return c;
}

}  // namespace boomsense::sim
