// Static bending of the boom under its own weight and the tool's, as a
// function of the pose: how far each unit's frame is turned against the rigid
// Denavit-Hartenberg chain.
//
// Euler-Bernoulli cantilevers in the boom's vertical plane (Gere and
// Timoshenko, Mechanics of Materials, table of beam deflections): a cantilever
// of length L clamped at x = 0 with a uniform load w, a tip force P and a tip
// moment M (all perpendicular to the beam, positive counter-clockwise in the
// plane spanned by the outward horizontal e_r and the vertical z) turns its
// cross-section at x by
//   theta(x) = w / (6 EI) (3 L^2 x - 3 L x^2 + x^3) + P / (2 EI) (2 L x - x^2) + M x / EI.
// The outer boom (elbow O3 to the tip) is clamped at O3 and carries its own
// weight and the tool; the inner boom (lift joint O2 to O3) is clamped at O2
// and carries its weight plus the outer boom's shear force and moment at O3;
// the slew column turns as a whole by M_foot / k_column; the telescope's play
// adds play * tanh(M3 / M0) at the extension. Gravity is taken along the base
// z (the chassis tilts by less than a degree). Only the frames turn; the
// points stay where the rigid chain puts them (their displacement, millimetres
// to a few centimetres, changes no reading but slowly).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Geometry>

#include "boomsense/sim/crane_instance.hpp"

namespace boomsense::sim {

// The bending state of the boom at one pose.
class BoomBending {
 public:
  BoomBending() = default;  // not bent
  // Points of the rigid chain in the base frame: the tip (tool pivot), the
  // elbow O3 and the lift joint O2; slew_rad: q1 (the boom's plane).
  BoomBending(const BoomStructure& boom, double gravity_mps2, const Eigen::Vector3d& tip, const Eigen::Vector3d& o3,
              const Eigen::Vector3d& o2, double slew_rad);
  // Rotation of unit 1..6's frame about axis_base() (rad, negative = drooping,
  // the boom's outer end going down) for the unit at base-frame point p.
  double unit_angle_rad(int unit, const Eigen::Vector3d& p) const;
  const Eigen::Vector3d& axis_base() const { return axis_; }  // e_r x z
  double inner_tip_rad() const { return inner_tip_; }
  double outer_tip_rad() const { return outer_tip_; }
  double column_rad() const { return column_; }
  double play_rad() const { return play_; }

 private:
  bool bent_ = false;
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitY();
  Eigen::Vector3d o2_, o3_, u1_, u2_;
  double L1_ = 0, L2_ = 0, w1_ = 0, P1_ = 0, M3_ = 0, w2_ = 0, P2_ = 0;
  double ei1_ = 1, ei2_ = 1;
  double inner_tip_ = 0, outer_tip_ = 0, column_ = 0, play_ = 0;
};

// Cantilever slope at x (see the header comment).
double cantilever_slope_rad(double length_m, double ei_nm2, double w_n_per_m, double tip_force_n, double tip_moment_nm,
                            double x_m);

}  // namespace boomsense::sim
