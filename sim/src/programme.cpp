#include "boomsense/sim/programme.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "boomsense/sim/rng.hpp"

namespace boomsense::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kSlewLimit = 170 * kDeg;

JointSample eval_move(const Move& m, double t_s) {
  const double tau = t_s - m.t0_s;
  const double span = m.to - m.from;
  if (tau <= 0.0) return {m.from, 0.0, 0.0};
  if (tau >= m.duration_s) return {m.to, 0.0, 0.0};
  const double ri = m.ramp_s, ro = m.ramp_out_s;
  const double v = span / (m.duration_s - ri / 2.0 - ro / 2.0);  // cruise rate: each ramp loses r/2 of travel
  if (tau < ri) {
    const double x = kPi * tau / ri;
    return {m.from + v * (tau / 2.0 - ri / (2.0 * kPi) * std::sin(x)), v * (1.0 - std::cos(x)) / 2.0,
            v * kPi / (2.0 * ri) * std::sin(x)};
  }
  const double sigma = m.duration_s - tau;
  if (sigma < ro) {
    const double x = kPi * sigma / ro;
    return {m.to - v * (sigma / 2.0 - ro / (2.0 * kPi) * std::sin(x)), v * (1.0 - std::cos(x)) / 2.0,
            -v * kPi / (2.0 * ro) * std::sin(x)};
  }
  return {m.from + v * (ri / 2.0 + (tau - ri)), v, 0.0};
}

using Targets = std::array<std::optional<double>, 5>;
using Pose = std::array<double, 5>;  // q1..q5 (rad, rad, rad, m, rad)

class Builder {
 public:
  Builder(const SimParams& p, const crane::Kinematics& k, uint64_t seed, const Pose& start)
      : p_(p), k_(k), rng_(seed), cur_(start) {
    for (size_t j = 0; j < 5; ++j) prog_.joints[j] = JointTrack(cur_[j]);
  }

  Rng& rng() { return rng_; }
  double now() const { return t_; }
  const Pose& cur() const { return cur_; }

  void label(const std::string& what) { prog_.labels.emplace_back(t_, what); }
  void pause(double s) { t_ += s; }
  // A pause after a motion: pause_range_s with probability pause_share, else
  // straight into the next one.
  void maybe_pause() {
    const auto& m = p_.motion;
    if (rng_.chance(m.pause_share)) {
      pause(rng_.uniform(m.pause_range_s));
    } else {
      pause(rng_.uniform(0.0, 0.3));
    }
  }

  // Moves the joints named in `targets` together; the slowest sets the time.
  // Returns the move's duration.
  double move(const Targets& targets, const Pose& rates, double ramp_s, double ramp_out_s = -1.0) {
    if (ramp_out_s < 0.0) ramp_out_s = ramp_s;
    double duration = ramp_s + ramp_out_s;
    for (size_t j = 0; j < 5; ++j) {
      if (targets[j] && rates[j] > 0) {
        duration = std::max(duration, std::abs(*targets[j] - cur_[j]) / rates[j] + (ramp_s + ramp_out_s) / 2.0);
      }
    }
    for (size_t j = 0; j < 5; ++j) {
      if (!targets[j] || *targets[j] == cur_[j]) continue;
      prog_.joints[j].add(Move{t_, duration, ramp_s, cur_[j], *targets[j], ramp_out_s});
      cur_[j] = *targets[j];
    }
    t_ += duration;
    return duration;
  }

  void jolt(double t0, int joint, double amplitude) {
    prog_.jolts.push_back(Jolt{t0, joint, amplitude, p_.impacts.rigid_frequency_hz, p_.impacts.rigid_decay_s});
  }

  crane::JointState pose() const {
    crane::JointState q;
    q.q1_rad = cur_[0];
    q.q2_rad = cur_[1];
    q.q3_rad = cur_[2];
    q.q4_m = cur_[3];
    q.q5_rad = cur_[4];
    return q;
  }

  // Horizontal unit vectors of the boom's plane at the current slew.
  std::array<double, 3> along() const { return {std::cos(cur_[0]), std::sin(cur_[0]), 0.0}; }
  std::array<double, 3> leftwards() const { return {-std::sin(cur_[0]), std::cos(cur_[0]), 0.0}; }

  void impact(double at_s, double arc_m, double peak, std::array<double, 3> dir, bool ground, const std::string& kind,
              double contact_s) {
    prog_.impacts.push_back(Impact{at_s, arc_m, peak, dir, ground, kind, contact_s});
    if (kind == "valve-slam" || kind == "chassis-knock") return;  // no push on the boom
    // Rigid-body response: a side push slews the boom in proportion to its
    // lever about the slew axis; a ground contact lifts it.
    const auto q = pose();
    const Eigen::Vector3d tip = k_.tip(q).translation();
    const double lever = std::hypot(tip.x(), tip.y());
    const double share = std::clamp(1.0 - arc_m / std::max(1e-3, k_.unit_arc_m(5, q)), 0.0, 1.0);
    if (ground) {
      jolt(at_s, 2, p_.impacts.rigid_rad_per_mps2 * peak);
    } else {
      const double side = dir[0] * leftwards()[0] + dir[1] * leftwards()[1];
      jolt(at_s, 1, p_.impacts.rigid_rad_per_mps2 * peak * side * share * std::min(1.0, lever / 5.0));
    }
  }
  double contact() { return rng_.uniform(p_.waves.contact_time_s); }

  Programme take(std::string name) {
    prog_.name = std::move(name);
    prog_.duration_s = t_;
    std::stable_sort(prog_.impacts.begin(), prog_.impacts.end(),
                     [](const Impact& a, const Impact& b) { return a.t_s < b.t_s; });
    std::stable_sort(prog_.jolts.begin(), prog_.jolts.end(),
                     [](const Jolt& a, const Jolt& b) { return a.t0_s < b.t0_s; });
    return std::move(prog_);
  }

  const SimParams& p() const { return p_; }
  const crane::Kinematics& k() const { return k_; }

 private:
  const SimParams& p_;
  const crane::Kinematics& k_;
  Rng rng_;
  Programme prog_;
  double t_ = 0.0;
  Pose cur_{};
};

using Motion = std::function<void(Builder&)>;

double sign(Rng& rng) { return rng.chance(0.5) ? 1.0 : -1.0; }

Pose rates(const SimParams& p, double slew_degps, double scale = 1.0) {
  const auto& m = p.motion;
  return {slew_degps * kDeg, m.lift_degps * kDeg * scale, m.transfer_degps * kDeg * scale, m.extension_mps * scale,
          m.rotator_degps * kDeg * scale};
}

double ramp(Builder& b) { return b.rng().uniform(b.p().motion.ramp_range_s); }
double abrupt(Builder& b) { return b.rng().uniform(b.p().motion.abrupt_ramp_range_s); }
double rate_scale(Builder& b) { return b.rng().uniform(b.p().motion.rate_scale); }
double amplitude_scale(Builder& b) { return b.rng().uniform(b.p().motion.amplitude_scale); }

double clamp_joint(const SimParams& p, size_t j, double v) {
  const auto& m = p.motion;
  if (j == 0) return std::clamp(v, -kSlewLimit, kSlewLimit);
  if (j == 1) return std::clamp(v, m.q2_min_deg * kDeg, m.q2_max_deg * kDeg);
  if (j == 2) return std::clamp(v, m.q3_min_deg * kDeg, m.q3_max_deg * kDeg);
  if (j == 3) return std::clamp(v, m.q4_min_m, m.q4_max_m);
  return v;
}

// A step of joint j by delta; if the limit would cut it, the other way.
double step_target(const Builder& b, size_t j, double delta) {
  const double from = b.cur()[j];
  double to = clamp_joint(b.p(), j, from + delta);
  if (std::abs(to - from) < 0.5 * std::abs(delta)) to = clamp_joint(b.p(), j, from - delta);
  return to;
}

// Slews by `angle`, reversing it if it would pass +-170 deg.
double slew(Builder& b, double angle_rad, double rate_degps, double ramp_s, double ramp_out_s = -1.0) {
  return b.move({step_target(b, 0, angle_rad), {}, {}, {}, {}}, rates(b.p(), rate_degps), ramp_s, ramp_out_s);
}

double joint_step(Builder& b, size_t j, double delta, double ramp_s, double scale = 1.0, double ramp_out_s = -1.0) {
  Targets t;
  t[j] = step_target(b, j, delta);
  return b.move(t, rates(b.p(), b.p().motion.slow_slew_degps, scale), ramp_s, ramp_out_s);
}

// Arc lengths of the centre line's points at the current pose (Kinematics::centre_line order).
std::vector<double> line_arcs(const Builder& b) {
  const auto line = b.k().centre_line(b.pose());
  std::vector<double> arc(line.size(), 0.0);
  for (size_t i = 1; i < line.size(); ++i) arc[i] = arc[i - 1] + (line[i] - line[i - 1]).norm();
  return arc;
}

// A knock at a cylinder when its valve closes abruptly (not a strike on the
// boom): joint 0 slew (cylinders at the column's foot), 1 lift (on the inner
// boom near O2), 2 transfer (near O3).
void valve_knock(Builder& b, size_t joint, double at_s) {
  const auto arc = line_arcs(b);
  double s = 0.0;
  std::array<double, 3> dir{0, 0, 1};
  if (joint == 0) {
    s = arc[6] - 0.1;
    dir = b.leftwards();
  } else if (joint == 1) {
    s = arc[4] - b.rng().uniform(0.5, 1.0);
  } else {
    s = arc[3] + b.rng().uniform(0.3, 0.7);
  }
  const auto& bp = b.p().bait;
  b.impact(at_s, s, b.rng().uniform(bp.valve_slam_peak_mps2), dir, false, "valve-slam",
           b.rng().uniform(bp.valve_slam_rise_s));
}

// A lever released abruptly: normal start, the valve slammed shut at the end;
// the joint rings on its oil column and the cylinder knocks.
void valve_slam(Builder& b) {
  const size_t joint = static_cast<size_t>(b.rng().uniform() * 3.0);
  const double amp = (joint == 0 ? b.rng().uniform(8.0, 20.0) : b.rng().uniform(3.0, 8.0)) * kDeg * sign(b.rng());
  // The slew's cross-port relief valves cap its deceleration: its stop takes
  // at least 0.2 s.
  const double r_out = joint == 0 ? std::max(0.2, abrupt(b)) : abrupt(b);
  b.label(joint == 0 ? "valve-slam-slew" : joint == 1 ? "valve-slam-lift" : "valve-slam-transfer");
  if (joint == 0) {
    slew(b, amp, b.p().motion.slow_slew_degps * rate_scale(b), ramp(b), r_out);
  } else {
    joint_step(b, joint, amp, ramp(b), rate_scale(b), r_out);
  }
  valve_knock(b, joint, b.now() - r_out / 2.0);
}

void chassis_knock(Builder& b, double at_s) {
  const auto arc = line_arcs(b);
  const double phi = b.rng().uniform(0.0, 2.0 * kPi);
  b.impact(at_s, arc.back() + b.rng().uniform(0.3, 1.5), b.rng().uniform(b.p().bait.chassis_knock_peak_mps2),
           {std::cos(phi), std::sin(phi), 0.0}, false, "chassis-knock", b.contact());
}

// The tool set down on the ground during a drive (a contact, not a strike on the boom).
void tool_touch(Builder& b) {
  b.label("tool-ground");
  joint_step(b, 1, -b.rng().uniform(3.0, 6.0) * kDeg, ramp(b), rate_scale(b), abrupt(b));
  b.impact(b.now(), 0.0, b.rng().uniform(b.p().bait.tool_touch_peak_mps2), {0, 0, 1}, true, "tool-ground", b.contact());
  b.pause(b.rng().uniform(0.8, 2.0));
  joint_step(b, 1, b.rng().uniform(3.0, 6.0) * kDeg, ramp(b), rate_scale(b));
}

// Stick-slip while the tool drags: small tool impacts at random intervals.
void drag(Builder& b, size_t joint, double delta, const std::array<double, 3>& dir) {
  const double t0 = b.now();
  joint_step(b, joint, delta, ramp(b), rate_scale(b));
  for (double t = t0 + b.rng().uniform(0.05, 0.25); t < b.now(); t += b.rng().uniform(0.05, 0.25)) {
    b.impact(t, 0.0, b.rng().uniform(1.0, 4.0), dir, false, "drag", b.contact());
  }
}

// The design document's elemental motions (3.4.2), each with its amplitude,
// rate and ramps drawn when it runs.
std::vector<std::pair<std::string, Motion>> elemental_motions(const SimParams& p) {
  const auto& m = p.motion;
  std::vector<std::pair<std::string, Motion>> list;
  auto add = [&](std::string name, Motion f) { list.emplace_back(std::move(name), std::move(f)); };
  auto slew_motion = [](double angle_deg, double rate_degps) {
    return [=](Builder& b) {
      slew(b, angle_deg * amplitude_scale(b) * kDeg, rate_degps * rate_scale(b), ramp(b));
      b.maybe_pause();
    };
  };
  add("slew-left-slow", slew_motion(45, m.slow_slew_degps));
  add("slew-right-slow", slew_motion(-45, m.slow_slew_degps));
  add("slew-left-fast", slew_motion(60, m.fast_slew_degps));
  add("slew-right-fast", slew_motion(-60, m.fast_slew_degps));
  auto sweep = [](double side) {
    return [=](Builder& b) {
      const auto& mp = b.p().motion;
      slew(b, side * b.rng().uniform(mp.constant_slew_deg) * kDeg, b.rng().uniform(mp.constant_slew_degps), ramp(b));
      b.maybe_pause();
    };
  };
  add("slew-sweep-left", sweep(1.0));
  add("slew-sweep-right", sweep(-1.0));
  auto step = [](size_t j, double delta) {
    return [=](Builder& b) {
      joint_step(b, j, delta * amplitude_scale(b), ramp(b), rate_scale(b));
      b.maybe_pause();
    };
  };
  add("lift-up", step(1, 12 * kDeg));
  add("lift-down", step(1, -12 * kDeg));
  add("transfer-up", step(2, 20 * kDeg));
  add("transfer-down", step(2, -20 * kDeg));
  add("extension-out", step(3, 0.7));
  add("extension-in", step(3, -0.7));
  add("rotator-left", step(4, 90 * kDeg));
  add("rotator-right", step(4, -90 * kDeg));
  add("pendulum-parallel", [](Builder& b) {
    joint_step(b, 2, 6 * amplitude_scale(b) * kDeg * sign(b.rng()), abrupt(b), rate_scale(b), abrupt(b));
    b.pause(b.rng().uniform(5.0, 10.0));
  });
  add("pendulum-perpendicular", [](Builder& b) {
    slew(b, 10 * amplitude_scale(b) * kDeg * sign(b.rng()), b.p().motion.fast_slew_degps * rate_scale(b), abrupt(b));
    b.pause(b.rng().uniform(5.0, 10.0));
  });
  for (const bool hard : {false, true}) {
    const double peak = hard ? p.impacts.hard_peak_mps2 : p.impacts.soft_peak_mps2;
    const std::string tag = hard ? "-hard" : "-soft";
    add("ground" + tag, [=](Builder& b) {
      joint_step(b, 1, -4 * kDeg, hard ? abrupt(b) : ramp(b));
      b.impact(b.now(), 0.0, peak * b.rng().uniform(0.7, 1.0), {0, 0, 1}, true, "ground" + tag, b.contact());
      b.pause(1.0);
      joint_step(b, 1, 4 * kDeg, ramp(b));
      b.maybe_pause();
    });
    add("obstacle-parallel" + tag, [=](Builder& b) {
      joint_step(b, 2, 5 * kDeg, hard ? abrupt(b) : ramp(b));
      const auto a = b.along();
      b.impact(b.now(), 0.0, peak * b.rng().uniform(0.7, 1.0), {-a[0], -a[1], 0}, false, "obstacle-parallel" + tag,
               b.contact());
      b.pause(1.0);
      joint_step(b, 2, -5 * kDeg, ramp(b));
      b.maybe_pause();
    });
    add("obstacle-perpendicular" + tag, [=](Builder& b) {
      slew(b, 6 * kDeg, b.p().motion.slow_slew_degps, hard ? abrupt(b) : ramp(b));
      const auto l = b.leftwards();
      b.impact(b.now(), 0.0, peak * b.rng().uniform(0.7, 1.0), {-l[0], -l[1], 0}, false, "obstacle-perpendicular" + tag,
               b.contact());
      b.pause(1.0);
      slew(b, -6 * kDeg, b.p().motion.slow_slew_degps, ramp(b));
      b.maybe_pause();
    });
  }
  add("drag-parallel", [](Builder& b) {
    joint_step(b, 1, -4 * kDeg, ramp(b));
    drag(b, 2, 12 * amplitude_scale(b) * kDeg, {-b.along()[0], -b.along()[1], 0});
    joint_step(b, 1, 4 * kDeg, ramp(b));
    b.maybe_pause();
  });
  add("drag-perpendicular", [](Builder& b) {
    joint_step(b, 1, -4 * kDeg, ramp(b));
    drag(b, 0, 15 * amplitude_scale(b) * kDeg, {-b.leftwards()[0], -b.leftwards()[1], 0});
    joint_step(b, 1, 4 * kDeg, ramp(b));
    b.maybe_pause();
  });
  add("drag-rotate", [](Builder& b) {
    drag(b, 4, 120 * amplitude_scale(b) * kDeg, b.leftwards());
    b.maybe_pause();
  });
  add("valve-slam", [](Builder& b) {
    valve_slam(b);
    b.maybe_pause();
  });
  return list;
}

template <typename T>
void shuffle(std::vector<T>& v, Rng& rng) {  // Fisher-Yates with our own uniform
  for (size_t i = v.size(); i > 1; --i) {
    const auto j = static_cast<size_t>(rng.uniform() * static_cast<double>(i));
    std::swap(v[i - 1], v[std::min(j, i - 1)]);
  }
}

// An operator's drive: drawn motions until `duration_s`, a constant-rate
// slew every few motions.
void drive(Builder& b, double duration_s) {
  const auto& m = b.p().motion;
  b.label("pause");
  b.pause(b.rng().uniform(1.0, 2.0));
  int since_slew = 2;
  while (b.now() < duration_s - 6.0) {
    const double u = b.rng().uniform();
    if (since_slew >= 3 || u < 0.2) {
      // Constant-rate slew: cruise for at least 2 s.
      const double rate = b.rng().uniform(m.constant_slew_degps);
      const double r = ramp(b);
      const double angle = std::max(b.rng().uniform(m.constant_slew_deg), rate * (2.5 + r));
      const double side = sign(b.rng());
      b.label(side > 0 ? "slew-sweep-left" : "slew-sweep-right");
      slew(b, side * angle * kDeg, rate, r);
      since_slew = 0;
    } else if (u < 0.5) {
      static const char* names[4][2] = {{"lift-up", "lift-down"},
                                        {"transfer-up", "transfer-down"},
                                        {"extension-out", "extension-in"},
                                        {"rotator-left", "rotator-right"}};
      static const double amp[4] = {10 * kDeg, 18 * kDeg, 0.6, 80 * kDeg};
      const auto j = static_cast<size_t>(b.rng().uniform() * 4.0);
      const double s = sign(b.rng());
      b.label(names[j][s > 0 ? 0 : 1]);
      const double scale = j < 2 ? m.joint_step_scale : 1.0;
      joint_step(b, j + 1, s * amp[j] * scale * amplitude_scale(b), ramp(b), rate_scale(b));
      ++since_slew;
    } else if (u < 0.65) {
      // Two levers at once, as operators do: lift with transfer, or slew with lift.
      b.label("combined");
      Targets t;
      t[1] = step_target(b, 1, sign(b.rng()) * 8 * kDeg * m.joint_step_scale * amplitude_scale(b));
      if (b.rng().chance(0.5)) {
        t[2] = step_target(b, 2, sign(b.rng()) * 15 * kDeg * m.joint_step_scale * amplitude_scale(b));
      } else {
        t[0] = step_target(b, 0, sign(b.rng()) * 30 * kDeg * amplitude_scale(b));
      }
      b.move(t, rates(b.p(), m.slow_slew_degps * rate_scale(b), rate_scale(b)), ramp(b));
      ++since_slew;
    } else if (u < 0.77) {
      const bool parallel = b.rng().chance(0.5);
      b.label(parallel ? "pendulum-parallel" : "pendulum-perpendicular");
      if (parallel) {
        joint_step(b, 2, sign(b.rng()) * 6 * kDeg * amplitude_scale(b), abrupt(b), rate_scale(b), abrupt(b));
      } else {
        slew(b, sign(b.rng()) * 10 * kDeg * amplitude_scale(b), m.fast_slew_degps * rate_scale(b), abrupt(b));
      }
      b.pause(b.rng().uniform(3.0, 6.0));
      ++since_slew;
    } else if (u < 0.9) {
      valve_slam(b);
      ++since_slew;
    } else {
      tool_touch(b);
      ++since_slew;
    }
    b.maybe_pause();
  }
  b.label("pause");
  b.pause(std::max(0.0, duration_s - b.now()));
}

void marker(Builder& b) {
  b.label("marker");
  joint_step(b, 1, 6 * kDeg, ramp(b));
  joint_step(b, 1, -6 * kDeg, ramp(b), 1.0, abrupt(b));
  b.impact(b.now(), 0.0, b.p().impacts.hard_peak_mps2 * b.rng().uniform(0.7, 1.0), {0, 0, 1}, true, "marker",
           b.contact());
  b.pause(b.rng().uniform(1.5, 3.0));
}

// One strike on the boom at arc s: from the right-hand side mostly (thesis
// 3.4.3), sometimes from the left or from above, never exactly square.
void strike(Builder& b, double at_s, double s) {
  const auto& im = b.p().impacts;
  const double u = b.rng().uniform();
  std::array<double, 3> dir = b.leftwards();
  if (u > 0.85) {
    dir = {0, 0, -1};
  } else if (u > 0.7) {
    dir = {-dir[0], -dir[1], 0};
  }
  for (auto& d : dir) d += 0.2 * b.rng().normal();
  // Log-uniform between soft and hard: many moderate strikes, a few very hard.
  const double peak = im.soft_peak_mps2 * std::pow(im.hard_peak_mps2 / im.soft_peak_mps2, b.rng().uniform());
  b.impact(at_s, s, peak, dir, false, "boom-strike", b.contact());
}

// A strike series at a drawn pose: marker, strikes on all five spans at
// stratified drawn positions (some while a joint moves), baits in between.
void strike_series(Builder& b, bool reversed) {
  const auto& m = b.p().motion;
  const auto& im = b.p().impacts;
  // Move to the series' pose and extension.
  b.label("series-pose");
  Targets t;
  t[0] = std::clamp(b.cur()[0] + b.rng().uniform(-60.0, 60.0) * kDeg, -90 * kDeg, 90 * kDeg);
  t[1] = b.rng().uniform(std::max(m.q2_min_deg, 0.0), std::min(m.q2_max_deg, 30.0)) * kDeg;
  t[2] = b.rng().uniform(std::max(m.q3_min_deg, -135.0), std::min(m.q3_max_deg, -70.0)) * kDeg;
  t[3] = b.rng().uniform(m.q4_min_m + 0.1, m.q4_max_m - 0.1);
  b.move(t, rates(b.p(), m.slow_slew_degps), ramp(b));
  b.pause(b.rng().uniform(1.5, 3.0));
  marker(b);
  // Positions: strikes_per_span per span, stratified; span 5 only on the
  // slew column (from unit 5 down to the column's foot), not the chassis.
  const auto q = b.pose();
  const auto arc = line_arcs(b);
  const auto n = im.strikes_per_span;
  std::vector<double> arcs;
  for (int span = 1; span <= 5; ++span) {
    const double s0 = b.k().unit_arc_m(span, q);
    double s1 = b.k().unit_arc_m(span + 1, q);
    if (span == 5) s1 = std::min(s1, arc[6] - 0.1);
    for (int i = 0; i < n; ++i) {
      const double pos = (i + b.rng().uniform(0.12, 0.88)) / n;
      arcs.push_back(s0 + pos * (s1 - s0));
    }
  }
  if (reversed) std::reverse(arcs.begin(), arcs.end());
  // Bait slots: after which strikes a bait comes.
  std::vector<size_t> bait_after;
  for (int k = 0; k < im.baits_per_series; ++k) {
    bait_after.push_back(static_cast<size_t>(b.rng().uniform() * static_cast<double>(arcs.size())));
  }
  for (size_t i = 0; i < arcs.size(); ++i) {
    b.label("strike");
    if (b.rng().chance(im.moving_share)) {
      // While a slow slew or lift runs.
      const double t0 = b.now();
      const double d = b.rng().chance(0.5)
                           ? slew(b, sign(b.rng()) * b.rng().uniform(8.0, 16.0) * kDeg, b.rng().uniform(3.0, 6.0), 1.0)
                           : joint_step(b, 1, sign(b.rng()) * b.rng().uniform(3.0, 6.0) * kDeg, 1.0, 0.5);
      strike(b, t0 + d * b.rng().uniform(0.35, 0.65), arcs[i]);
    } else {
      strike(b, b.now(), arcs[i]);
    }
    b.pause(b.rng().uniform(im.interval_s));
    for (size_t k : bait_after) {
      if (k != i) continue;
      if (b.rng().chance(0.5)) {
        valve_slam(b);
      } else {
        chassis_knock(b, b.now());
      }
      b.pause(b.rng().uniform(im.interval_s));
    }
  }
}

// A start pose drawn within the working ranges.
Pose draw_start(const SimParams& p, Rng& rng) {
  const auto& m = p.motion;
  return {rng.uniform(-60.0, 60.0) * kDeg, rng.uniform(m.q2_min_deg + 10.0, m.q2_max_deg - 10.0) * kDeg,
          rng.uniform(m.q3_min_deg + 20.0, m.q3_max_deg - 20.0) * kDeg, rng.uniform(m.q4_min_m, m.q4_max_m),
          rng.uniform(-90.0, 90.0) * kDeg};
}

}  // namespace

void JointTrack::add(const Move& move) {
  Move m = move;
  if (m.ramp_out_s < 0.0) m.ramp_out_s = m.ramp_s;
  m.duration_s = std::max(m.duration_s, 2e-3);
  m.ramp_s = std::max(m.ramp_s, 1e-3);
  m.ramp_out_s = std::max(m.ramp_out_s, 1e-3);
  if (m.ramp_s + m.ramp_out_s > m.duration_s) {
    const double f = m.duration_s / (m.ramp_s + m.ramp_out_s);
    m.ramp_s *= f;
    m.ramp_out_s *= f;
  }
  if (!moves_.empty() && m.t0_s < moves_.back().t0_s + moves_.back().duration_s - 1e-9) {
    throw std::logic_error("JointTrack: overlapping moves");
  }
  moves_.push_back(m);
}

JointSample JointTrack::at(double t_s) const {
  auto it = std::upper_bound(moves_.begin(), moves_.end(), t_s, [](double t, const Move& m) { return t < m.t0_s; });
  if (it == moves_.begin()) return {initial_, 0.0, 0.0};
  return eval_move(*(it - 1), t_s);
}

const char* programme_kind_names() { return "motion, impacts, random, still, drive"; }

ProgrammeKind parse_programme_kind(const std::string& name) {
  if (name == "motion") return ProgrammeKind::kMotion;
  if (name == "impacts") return ProgrammeKind::kImpacts;
  if (name == "random") return ProgrammeKind::kRandom;
  if (name == "still") return ProgrammeKind::kStill;
  if (name == "drive") return ProgrammeKind::kDrive;
  throw std::invalid_argument("programme '" + name + "' is not one of " + programme_kind_names());
}

Programme build_programme(ProgrammeKind kind, const SimParams& params, const crane::Kinematics& kinematics,
                          uint64_t seed, double duration_s) {
  Rng start_rng(stream_seed(seed, 1001));
  const auto& mi = params.motion.initial;
  const Pose initial{mi[0] * kDeg, mi[1] * kDeg, mi[2] * kDeg, mi[3], mi[4] * kDeg};
  Builder b(params, kinematics, stream_seed(seed, 1000),
            kind == ProgrammeKind::kStill ? initial : draw_start(params, start_rng));
  const auto list = elemental_motions(params);
  // The scripted programmes open with a pause, then repeat their body
  // (reshuffled) until duration_s is filled; once if duration_s is 0.
  auto pause_then_repeat = [&](const auto& body) {
    b.label("pause");
    b.pause(params.motion.pause_s);
    do {
      body();
    } while (duration_s > 0 && b.now() < duration_s);
  };
  // The elemental motions (indices into list), reshuffled each time round.
  auto run_shuffled = [&](std::vector<size_t> motions) {
    pause_then_repeat([&] {
      shuffle(motions, b.rng());
      for (size_t i : motions) {
        if (duration_s > 0 && b.now() >= duration_s) return;
        b.label(list[i].first);
        list[i].second(b);
      }
    });
  };
  std::vector<size_t> order(list.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::string name;
  switch (kind) {
    case ProgrammeKind::kStill:
      name = "still";
      b.label("still");
      b.pause(duration_s > 0 ? duration_s : 60.0);
      break;
    case ProgrammeKind::kMotion:
      name = "motion";
      run_shuffled(order);
      break;
    case ProgrammeKind::kRandom: {
      name = "random";
      std::vector<size_t> tripled;
      for (int r = 0; r < 3; ++r) tripled.insert(tripled.end(), order.begin(), order.end());
      run_shuffled(tripled);
      break;
    }
    case ProgrammeKind::kDrive:
      name = "drive";
      drive(b, duration_s > 0 ? duration_s : 180.0);
      break;
    case ProgrammeKind::kImpacts:
      name = "impacts";
      pause_then_repeat([&] {
        for (int s = 0; s < params.impacts.series; ++s) strike_series(b, s % 2 == 1);
        marker(b);
      });
      break;
  }
  Programme p = b.take(name);
  if (duration_s > 0) {
    p.duration_s = duration_s;
    std::erase_if(p.impacts, [&](const Impact& i) { return i.t_s >= duration_s; });
  }
  return p;
}

}  // namespace boomsense::sim
