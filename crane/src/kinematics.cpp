#include "boomsense/crane/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace boomsense::crane {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

DhLink link(double alpha_deg, double a_m, double d_m, double theta_deg, LinkVariable variable = LinkVariable::kNone) {
  return DhLink{alpha_deg * kDeg, a_m, d_m, theta_deg * kDeg, variable};
}

void check_unit(int unit) {
  if (unit < 1 || unit > kUnitCount) {
    throw std::out_of_range("crane: unit " + std::to_string(unit) + " is not in 1..6");
  }
}

// Closest point of segment [a, b] to p, as the parameter in [0, 1].
double closest_on_segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return 0.0;
  return std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
}

}  // namespace

Geometry default_geometry() {
  Geometry g;
  // Table 1 (tip), design document section 4.3.1.
  g.tip_links = {link(0, 0, 1.59, 0, LinkVariable::kQ1), link(90, -0.09, 0, 0, LinkVariable::kQ2),
                 link(0, 2.99, 0, 0, LinkVariable::kQ3), link(-90, -0.24, 0, 0, LinkVariable::kQ4)};
  // Table 2 (units), as INTERFACES section 4 restores it.
  g.unit_chains[0] = UnitChain{5, {link(-90, -0.10, -0.10, -135)}};                                      // unit 2
  g.unit_chains[1] = UnitChain{4, {link(-90, -0.24, 0.47, -90), link(90, 0, -0.10, 0)}};                 // unit 3
  g.unit_chains[2] = UnitChain{3, {link(-90, 2.30, 0, 0), link(0, 0, -0.10, -90)}};                      // unit 4
  g.unit_chains[3] = UnitChain{1, {link(0, 0, 1.48, -90, LinkVariable::kQ1), link(-87.5297, 0, 0, 0)}};  // unit 5
  return g;
}

namespace {
// A link's theta and d with its joint variable applied, as cos/sin of theta
// and d (the cached cos/sin when theta carries no joint).
struct LinkAtJoint {
  double ct, st, d;
};
LinkAtJoint at_joint(const DhLink& l, const std::array<double, 4>& cs, const JointState& q) {
  double theta = l.theta_rad;
  double d = l.d_m;
  switch (l.variable) {
    case LinkVariable::kNone: return {cs[2], cs[3], d};
    case LinkVariable::kQ1: theta += q.q1_rad; break;
    case LinkVariable::kQ2: theta += q.q2_rad; break;
    case LinkVariable::kQ3: theta += q.q3_rad; break;
    case LinkVariable::kQ4: return {cs[2], cs[3], d + q.q4_m};
  }
  return {std::cos(theta), std::sin(theta), d};
}

// T = Rx(alpha) Tx(a) Rz(theta) Tz(d) with cos/sin(alpha) given (they are
// constant per link; the kinematics caches them).
// cs: cos/sin of alpha, then of theta_rad (used when theta carries no joint).
Eigen::Isometry3d dh_transform_cs(const DhLink& l, const std::array<double, 4>& cs, const JointState& q) {
  const double ca = cs[0], sa = cs[1];
  const auto [ct, st, d] = at_joint(l, cs, q);
  Eigen::Isometry3d t;
  t.matrix() << ct, -st, 0, l.a_m, ca * st, ca * ct, -sa, -sa * d, sa * st, sa * ct, ca, ca * d, 0, 0, 0, 1;
  return t;
}

// t <- t * T_link, written out on the rotation's columns (the hot path of
// the simulator: three poses per sample).
void apply_link(Eigen::Isometry3d& t, const DhLink& l, const std::array<double, 4>& cs, const JointState& q) {
  const double ca = cs[0], sa = cs[1];
  const auto [ct, st, d] = at_joint(l, cs, q);
  const Eigen::Vector3d x = t.linear().col(0), y = t.linear().col(1), z = t.linear().col(2);
  t.translation() += l.a_m * x + d * (ca * z - sa * y);
  t.linear().col(0) = ct * x + st * (ca * y + sa * z);
  t.linear().col(1) = -st * x + ct * (ca * y + sa * z);
  t.linear().col(2) = ca * z - sa * y;
}

// Rounds cos/sin of the tables' right angles to exact 0/1 so hand-computed
// poses compare exactly.
void cos_sin(double angle, double& c, double& s) {
  c = std::cos(angle);
  s = std::sin(angle);
  if (std::abs(c) < 1e-15) c = 0.0;
  if (std::abs(s) < 1e-15) s = 0.0;
}

std::array<double, 4> link_cos_sin(const DhLink& l) {
  std::array<double, 4> cs{};
  cos_sin(l.alpha_rad, cs[0], cs[1]);
  cos_sin(l.theta_rad, cs[2], cs[3]);
  return cs;
}
}  // namespace

Eigen::Isometry3d dh_transform(const DhLink& l, const JointState& q) {
  // Modified DH (Khalil and Dombre): T = Rx(alpha) Tx(a) Rz(theta) Tz(d).
  return dh_transform_cs(l, link_cos_sin(l), q);
}

Kinematics::Kinematics(Geometry geometry) : geometry_(std::move(geometry)) {
  for (size_t i = 0; i < 4; ++i) tip_cs_[i] = link_cos_sin(geometry_.tip_links[i]);
  for (size_t u = 0; u < 4; ++u) {
    for (const auto& l : geometry_.unit_chains[u].links) unit_cs_[u].push_back(link_cos_sin(l));
  }
}

Eigen::Isometry3d Kinematics::tip_link(size_t i, const JointState& q) const {
  return dh_transform_cs(geometry_.tip_links[i], tip_cs_[i], q);
}

Eigen::Isometry3d Kinematics::tip(const JointState& q) const {
  Eigen::Isometry3d t = tip_link(0, q);
  for (size_t i = 1; i < 4; ++i) apply_link(t, geometry_.tip_links[i], tip_cs_[i], q);
  return t;
}

Kinematics::TipFrames Kinematics::tip_frames(const JointState& q) const {
  TipFrames f;
  f[0] = tip_link(0, q);
  for (size_t i = 1; i < 4; ++i) {
    f[i] = f[i - 1];
    apply_link(f[i], geometry_.tip_links[i], tip_cs_[i], q);
  }
  return f;
}

Eigen::Isometry3d Kinematics::unit_frame(int unit, const JointState& q) const {
  return unit_frame(unit, q, tip_frames(q));
}

Eigen::Isometry3d Kinematics::unit_frame(int unit, const JointState& q, const TipFrames& frames) const {
  check_unit(unit);
  if (unit == 6) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = geometry_.unit6_position_m;
    return t;
  }
  if (unit == 1) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(q.sway_x_rad, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(q.sway_y_rad, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(q.q1_rad + q.q5_rad, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = r;
    t.translation() = frames[3].translation() + r * Eigen::Vector3d(0, 0, -geometry_.unit1_below_pivot_m);
    return t;
  }
  const UnitChain& chain = geometry_.unit_chains[static_cast<size_t>(unit - 2)];
  // Table 1's links 1..first_link-1, then the unit's Table 2 links.
  Eigen::Isometry3d t =
      chain.first_link > 1 ? frames[static_cast<size_t>(chain.first_link - 2)] : Eigen::Isometry3d::Identity();
  const auto& cs = unit_cs_[static_cast<size_t>(unit - 2)];
  for (size_t i = 0; i < chain.links.size(); ++i) apply_link(t, chain.links[i], cs[i], q);
  return t;
}

std::vector<Eigen::Vector3d> Kinematics::centre_line(const JointState& q) const {
  // Frames 1..3 of Table 1, then the elbow offset a4 along x3, then d4 to the tip.
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::array<Eigen::Vector3d, 3> joint;
  for (size_t i = 0; i < 3; ++i) {
    t = t * tip_link(i, q);
    joint[i] = t.translation();
  }
  const Eigen::Vector3d elbow_offset = joint[2] + t.linear().col(0) * geometry_.tip_links[3].a_m;
  const Eigen::Vector3d tip_m = tip(q).translation();
  return {unit_frame(1, q).translation(), tip_m, elbow_offset, joint[2], joint[1], joint[0], Eigen::Vector3d::Zero(),
          geometry_.unit6_position_m};
}

double Kinematics::unit_arc_m(int unit, const JointState& q) const {
  check_unit(unit);
  const auto line = centre_line(q);
  if (unit == 1) return 0.0;
  const Eigen::Vector3d p = unit_frame(unit, q).translation();
  double best_dist = std::numeric_limits<double>::infinity();
  double best_arc = 0.0;
  double arc = 0.0;
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const double seg = (line[i + 1] - line[i]).norm();
    const double u = closest_on_segment(line[i], line[i + 1], p);
    const double dist = (line[i] + u * (line[i + 1] - line[i]) - p).norm();
    // Ties (a unit level with a joint) go to the earlier segment.
    if (dist < best_dist - 1e-12) {
      best_dist = dist;
      best_arc = arc + u * seg;
    }
    arc += seg;
  }
  return best_arc;
}

double Kinematics::span_arc_m(int span, double position, const JointState& q) const {
  if (span < 1 || span > kSpanCount) {
    throw std::out_of_range("crane: span " + std::to_string(span) + " is not in 1..5");
  }
  const double s0 = unit_arc_m(span, q);
  const double s1 = unit_arc_m(span + 1, q);
  return s0 + position * (s1 - s0);
}

Eigen::Vector3d Kinematics::point_at_arc(double s_m, const JointState& q) const {
  const auto line = centre_line(q);
  double arc = 0.0;
  if (s_m <= 0.0) return line.front();
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const double seg = (line[i + 1] - line[i]).norm();
    if (s_m <= arc + seg && seg > 0.0) return line[i] + (s_m - arc) / seg * (line[i + 1] - line[i]);
    arc += seg;
  }
  return line.back();
}

}  // namespace boomsense::crane
