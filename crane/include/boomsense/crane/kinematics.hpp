// Forward kinematics of the design document's crane (section 4.3.1, Tables 1
// and 2; ../shared/INTERFACES.md section 4).
//
// Modified Denavit-Hartenberg after Khalil and Dombre: the transform of link i
// is T_i = Rx(alpha_i) Tx(a_i) Rz(theta_i) Tz(d_i). The base frame is unit 6's
// frame (tractor chassis, z up); every pose here is relative to it.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Geometry>

#include "boomsense/crane/joint_state.hpp"

namespace boomsense::crane {

inline constexpr int kUnitCount = 6;
inline constexpr int kSpanCount = 5;

// Which joint variable a link carries: q1..q3 add to theta, q4 adds to d.
enum class LinkVariable { kNone, kQ1, kQ2, kQ3, kQ4 };

struct DhLink {
  double alpha_rad = 0.0;
  double a_m = 0.0;
  double d_m = 0.0;        // constant part of d
  double theta_rad = 0.0;  // constant part of theta
  LinkVariable variable = LinkVariable::kNone;
};

// Table 2: a unit's chain takes Table 1's links 1..first_link-1, then these.
struct UnitChain {
  int first_link = 1;         // DH index i of links.front()
  std::vector<DhLink> links;  // Table 2 rows for this unit, in order
};

struct Geometry {
  std::array<DhLink, 4> tip_links;       // Table 1, i = 1..4
  std::array<UnitChain, 4> unit_chains;  // units 2, 3, 4, 5
  double unit1_below_pivot_m = 0.8;      // INTERFACES section 4: "about 0.8 m"
  // Unit 6 sits on the chassis at the base frame's origin, the foot of the
  // slew column (INTERFACES section 4): span 5 runs from unit 5 down the
  // column's centre line to it. Its frame is the base frame.
  Eigen::Vector3d unit6_position_m{0.0, 0.0, 0.0};
};

// Tables 1 and 2 of the design document as INTERFACES section 4 gives them.
Geometry default_geometry();

// T = Rx(alpha) Tx(a) Rz(theta) Tz(d), with the link's variable taken from q.
Eigen::Isometry3d dh_transform(const DhLink& link, const JointState& q);

class Kinematics {
 public:
  explicit Kinematics(Geometry geometry = default_geometry());

  const Geometry& geometry() const { return geometry_; }

  // T_base_tip: frame 4 of Table 1 (the tool pivot is its origin).
  Eigen::Isometry3d tip(const JointState& q) const;

  // Frames 1..4 of Table 1 (T_base_1, T_base_2, ...); [3] is the tip.
  using TipFrames = std::array<Eigen::Isometry3d, 4>;
  TipFrames tip_frames(const JointState& q) const;
  // unit_frame() reusing tip_frames(q) (callers that also need the tip).
  Eigen::Isometry3d unit_frame(int unit, const JointState& q, const TipFrames& frames) const;

  // T_base_unit: the unit's sensor frame. Units 2-5: last frame of the unit's
  // chain; unit 6: the base frame at its mounting point; unit 1: the tool
  // frame, z along the pole towards the pivot, rotated by q1 + q5 about it,
  // the pole tilted by sway_x then sway_y (base axes), 0.8 m below the pivot.
  // Throws std::out_of_range for a unit outside 1..6.
  Eigen::Isometry3d unit_frame(int unit, const JointState& q) const;

  // The boom's centre line as a polyline through the joints, from unit 1 to
  // unit 6: unit 1, tip (pivot), end of the elbow offset, elbow (O3), lift
  // joint (O2), slew column top (O1), base origin, unit 6.
  std::vector<Eigen::Vector3d> centre_line(const JointState& q) const;

  // Arc length (m) along the centre line from unit 1 to the point of the
  // centre line nearest to the unit. 0 for unit 1.
  double unit_arc_m(int unit, const JointState& q) const;

  // Arc length of `position` (0 at unit `span`, 1 at unit span+1) on span
  // 1..5 (INTERFACES section 4, "Times and positions").
  double span_arc_m(int span, double position, const JointState& q) const;

  // The point of the centre line at arc length s (clamped to its ends).
  Eigen::Vector3d point_at_arc(double s_m, const JointState& q) const;

 private:
  Eigen::Isometry3d tip_link(size_t i, const JointState& q) const;

  Geometry geometry_;
  // cos, sin of alpha and of the constant theta, per link (computed once).
  std::array<std::array<double, 4>, 4> tip_cs_{};
  std::array<std::vector<std::array<double, 4>>, 4> unit_cs_;
};

}  // namespace boomsense::crane
