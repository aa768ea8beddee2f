// Scripted motion programmes (design document section 3.4): joint
// trajectories built from smooth moves, plus impact and transient events.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "boomsense/crane/kinematics.hpp"
#include "boomsense/sim/params.hpp"

namespace boomsense::sim {

// One move of one joint: from `from` to `to` over [t0_s, t0_s + duration_s]
// with raised-cosine velocity ramps of ramp_s at the start and ramp_out_s at
// the end, so velocity is constant in between (a constant-rate slew) and
// acceleration is continuous. A short ramp_out_s is a valve slammed shut.
struct Move {
  double t0_s = 0.0;
  double duration_s = 1.0;
  double ramp_s = 0.0;
  double from = 0.0;
  double to = 0.0;
  double ramp_out_s = -1.0;  // < 0: the same as ramp_s
};

struct JointSample {
  double q = 0.0, qd = 0.0, qdd = 0.0;  // rad or m, per s, per s^2
};

class JointTrack {
 public:
  explicit JointTrack(double initial = 0.0) : initial_(initial) {}
  // Moves must be appended in time order and not overlap.
  void add(const Move& move);
  JointSample at(double t_s) const;
  double final_value() const { return moves_.empty() ? initial_ : moves_.back().to; }
  const std::vector<Move>& moves() const { return moves_; }

 private:
  double initial_;
  std::vector<Move> moves_;
};

// A strike on the boom or tool at arc_m along the centre line from unit 1
// (crane::Kinematics::unit_arc_m); direction_base is the push's unit vector in
// the base frame; `ground` marks tool contacts that also kick the sway.
// Kinds: "boom-strike" (a strike on the boom), "marker" (the tool set hard on
// the ground to mark a series), tool contacts ("ground-soft", "tool-ground",
// "obstacle-...", "drag"), and transients that are not strikes on the boom:
// "valve-slam" (a knock at a cylinder when a valve closes abruptly) and
// "chassis-knock" (something knocks the tractor; arc beyond unit 6).
struct Impact {
  double t_s = 0.0;
  double arc_m = 0.0;
  double peak_mps2 = 10.0;
  std::array<double, 3> direction_base{0, 1, 0};
  bool ground = false;
  std::string kind;
  double contact_s = 0.002;  // contact (or rise) time of the force
};

// A damped rigid-body jolt added to one joint: A e^{-tau/decay} (1 - cos w tau)
// for tau = t - t0 >= 0 (continuous position and velocity at onset).
struct Jolt {
  double t0_s = 0.0;
  int joint = 2;  // 1..4
  double amplitude = 0.0;
  double frequency_hz = 1.6;
  double decay_s = 0.5;
};

struct Programme {
  std::string name;
  double duration_s = 0.0;
  std::array<JointTrack, 5> joints;                    // q1..q5 (rad, rad, rad, m, rad)
  std::vector<Impact> impacts;                         // sorted by t_s
  std::vector<Jolt> jolts;                             // sorted by t0_s
  std::vector<std::pair<double, std::string>> labels;  // (t_s, elemental motion)
};

enum class ProgrammeKind { kMotion, kImpacts, kRandom, kStill, kDrive };

// Every kind but kStill is drawn per seed: its start pose, its order, every
// motion's amplitude, rate, ramps and the pauses after it.
// kMotion: the design document's session (3.4.2) in a shuffled order: each
// joint each way, slow/fast/constant-rate slews, pendulum swings parallel and
// perpendicular, ground and obstacle contacts soft and hard, dragging,
// pauses. kRandom: that list three times, shuffled (3.4.3). kDrive: an
// operator's drive of drawn joint moves, combined moves, constant-rate slews
// of drawn rate and length, pendulum swings, valve slams, the tool set on the
// ground, pauses of 2-4 s after some motions (duration_s, default 180 s).
// kImpacts: impacts.series strike series (3.4.3), each at its own drawn pose
// and extension between markers, impacts.strikes_per_span strikes per span
// on all five spans at drawn positions, some while a joint moves, with baits
// (valve slams, chassis knocks) in between. kStill: motion.initial held.
// The list is repeated (reshuffled) or cut to fill duration_s if > 0.
Programme build_programme(ProgrammeKind kind, const SimParams& params, const crane::Kinematics& kinematics,
                          uint64_t seed, double duration_s);

ProgrammeKind parse_programme_kind(const std::string& name);  // throws std::invalid_argument
const char* programme_kind_names();                           // "motion, impacts, random, still, drive"

}  // namespace boomsense::sim
