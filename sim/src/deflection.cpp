#include "boomsense/sim/deflection.hpp"

#include <algorithm>
#include <cmath>

namespace boomsense::sim {

double cantilever_slope_rad(double L, double ei, double w, double P, double M, double x) {
  x = std::clamp(x, 0.0, L);
  return w / (6.0 * ei) * (3.0 * L * L * x - 3.0 * L * x * x + x * x * x) + P / (2.0 * ei) * (2.0 * L * x - x * x) +
         M * x / ei;
}

BoomBending::BoomBending(const BoomStructure& b, double g, const Eigen::Vector3d& tip, const Eigen::Vector3d& o3,
                         const Eigen::Vector3d& o2, double slew_rad) {
  const Eigen::Vector3d e_r(std::cos(slew_rad), std::sin(slew_rad), 0.0);
  axis_ = e_r.cross(Eigen::Vector3d::UnitZ());
  L1_ = (o3 - o2).norm();
  L2_ = (tip - o3).norm();
  if (!b.enabled || L1_ < 1e-6 || L2_ < 1e-6) return;
  bent_ = true;
  o2_ = o2;
  o3_ = o3;
  u1_ = (o3 - o2) / L1_;
  u2_ = (tip - o3) / L2_;
  ei1_ = b.inner_ei_nm2;
  ei2_ = b.outer_ei_nm2;
  // Signed outward horizontal components: the share of a vertical load that
  // is perpendicular to the segment, with its sign in the e_r-z plane.
  const double r1 = u1_.dot(e_r), r2 = u2_.dot(e_r);
  const double m1 = b.inner_mass_kg_per_m, m2 = b.outer_mass_kg_per_m, mt = b.tool_mass_kg;
  // Outer boom, clamped at O3: its weight and the tool's.
  w2_ = -m2 * g * r2;
  P2_ = -mt * g * r2;
  // Moment of the outer boom and the tool about O3 (counter-clockwise), which
  // the transfer cylinder passes on to the inner boom's end.
  M3_ = -g * (m2 * L2_ * L2_ * r2 / 2.0 + mt * L2_ * r2);
  // Inner boom, clamped at O2: its weight, the outer part's weight as a tip
  // force, M3 as a tip moment.
  w1_ = -m1 * g * r1;
  P1_ = -g * (m2 * L2_ + mt) * r1;
  // Column foot: the moment of every mass about the slew axis.
  auto lever = [&](const Eigen::Vector3d& p) { return p.dot(e_r); };
  const double M_foot = -g * (m1 * L1_ * lever((o2 + o3) / 2.0) + m2 * L2_ * lever((o3 + tip) / 2.0) + mt * lever(tip));
  column_ = M_foot / b.column_stiffness_nm_per_rad;
  inner_tip_ = cantilever_slope_rad(L1_, ei1_, w1_, P1_, M3_, L1_);
  outer_tip_ = cantilever_slope_rad(L2_, ei2_, w2_, P2_, 0.0, L2_);
  play_ = b.telescope_play_rad * std::tanh(M3_ / b.telescope_play_moment_nm);
}

double BoomBending::unit_angle_rad(int unit, const Eigen::Vector3d& p) const {
  if (!bent_) return 0.0;
  switch (unit) {
    case 2:  // on the extension's end: both booms, the column and the telescope's play
      return column_ + inner_tip_ + cantilever_slope_rad(L2_, ei2_, w2_, P2_, 0.0, (p - o3_).dot(u2_)) + play_;
    case 3:  // on the outer boom's housing
      return column_ + inner_tip_ + cantilever_slope_rad(L2_, ei2_, w2_, P2_, 0.0, (p - o3_).dot(u2_));
    case 4:  // on the inner boom
      return column_ + cantilever_slope_rad(L1_, ei1_, w1_, P1_, M3_, (p - o2_).dot(u1_));
    case 5:  // on the column
      return column_;
    default:  // unit 1 hangs on the tool's pivot; unit 6 is the chassis (its lean is the chassis model's)
      return 0.0;
  }
}

}  // namespace boomsense::sim
