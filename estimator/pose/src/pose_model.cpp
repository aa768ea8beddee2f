#include "boomsense/pose/pose_model.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#include "boomsense/pose/joint_angles.hpp"

namespace boomsense::pose {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Unknowns: beta2 beta3 beta3u2 | p3 p4 p5 p2 (3 each) | b2 b3 b3u2 (2 each).
enum Index : int { kBeta2 = 0, kBeta3 = 1, kBeta3u2 = 2, kP3 = 3, kP4 = 6, kP5 = 9, kP2 = 12, kB2 = 15, kB3 = 17,
                   kB3u2 = 19, kN = 21 };
using Vec = Eigen::Matrix<double, kN, 1>;
using Mat = Eigen::Matrix<double, kN, kN>;

double circular_mean(double a, double b) { return wrap_angle(a + 0.5 * wrap_angle(b - a)); }

bool complete(const ModelSample& s) { return s.valid[3] && s.valid[4] && s.valid[5]; }

double lever(const ModelSample& s, int unit, const Eigen::Vector3d& p) {
  const auto& g = s.lever_rad_per_m[static_cast<size_t>(unit)];
  return g[0] * p.x() + g[1] * p.y() + g[2] * p.z();
}

// The three equations' rows at a sample: coefficients and right-hand side,
// so that row . x - rhs is the model's error (rad).
struct Equation {
  Vec row = Vec::Zero();
  double rhs = 0;
};

Equation eq_lift(const ModelSample& s) {
  Equation e;
  e.row(kBeta2) = 1.0;
  for (int k = 0; k < 3; ++k) {
    e.row(kP4 + k) = -s.lever_rad_per_m[4][static_cast<size_t>(k)];
    e.row(kP5 + k) = s.lever_rad_per_m[5][static_cast<size_t>(k)];
  }
  for (int k = 0; k < 2; ++k) e.row(kB2 + k) = s.bend[static_cast<size_t>(k)];
  e.rhs = s.q2_ref_rad + s.gamma_rad[4] - s.gamma_rad[5];
  return e;
}

Equation eq_outer(const ModelSample& s, int unit) {
  Equation e;
  const bool u2 = unit == 2;
  e.row(u2 ? kBeta3u2 : kBeta3) = 1.0;
  for (int k = 0; k < 3; ++k) {
    e.row((u2 ? kP2 : kP3) + k) = -s.lever_rad_per_m[static_cast<size_t>(unit)][static_cast<size_t>(k)];
    e.row(kP5 + k) = s.lever_rad_per_m[5][static_cast<size_t>(k)];
  }
  for (int k = 0; k < 2; ++k) e.row((u2 ? kB3u2 : kB3) + k) = s.bend[static_cast<size_t>(k)];
  e.rhs = s.q2_ref_rad + s.q3_ref_rad + s.gamma_rad[static_cast<size_t>(unit)] - s.gamma_rad[5];
  return e;
}

PoseModel unpack(const Vec& x, const PoseModelTerms& terms) {
  PoseModel m;
  m.terms = terms;
  m.beta2_rad = wrap_angle(x(kBeta2));
  m.beta3_rad = wrap_angle(x(kBeta3));
  m.beta3_unit2_rad = wrap_angle(x(kBeta3u2));
  // A term left out is held at 0 by a stiff prior, which leaves ~1e-20 in
  // the solution: exact zeros instead, so pose.json carries only what was fitted.
  if (terms.lever_arms) {
    m.offset_m[3] = x.segment<3>(kP3);
    m.offset_m[4] = x.segment<3>(kP4);
    m.offset_m[5] = x.segment<3>(kP5);
    if (terms.unit2) m.offset_m[2] = x.segment<3>(kP2);
  }
  const auto bend = [&](int base) {
    return Eigen::Vector2d(terms.bend_inner ? x(base) : 0.0, terms.bend_outer ? x(base + 1) : 0.0);
  };
  m.bend_q2_rad = bend(kB2);
  m.bend_q3_rad = bend(kB3);
  if (terms.unit2) m.bend_q3_unit2_rad = bend(kB3u2);
  return m;
}

}  // namespace

std::string PoseModelTerms::describe() const {
  std::string s = "offsets";
  if (lever_arms) s += " + lever arms";
  if (bend_inner) s += " + inner-boom bending";
  if (bend_outer) s += " + outer-boom bending";
  if (unit2) s += " + unit 2";
  return s;
}

std::array<double, 2> bend_regressors(double q2_rad, double q3_rad) {
  // Inclinations of the inner boom (q2) and of the outer boom's telescope
  // (q2 + q3 + 90 deg, INTERFACES section 5) on Table 1's chain.
  return {std::cos(q2_rad), std::cos(q2_rad + q3_rad + 0.5 * kPi)};
}

ModelAngles evaluate(const PoseModel& m, const ModelSample& s, const std::array<double, 2>& f_at) {
  // The bending terms held at the ends of the range they were fitted on.
  const std::array<double, 2> f{std::clamp(f_at[0], m.bend_f_min[0], m.bend_f_max[0]),
                                std::clamp(f_at[1], m.bend_f_min[1], m.bend_f_max[1])};
  const auto dot = [&](const Eigen::Vector2d& b) { return b.x() * f[0] + b.y() * f[1]; };
  const double g5 = s.gamma_rad[5] + lever(s, 5, m.offset_m[5]);
  const double g4 = s.gamma_rad[4] + lever(s, 4, m.offset_m[4]);
  const double g3 = s.gamma_rad[3] + lever(s, 3, m.offset_m[3]);
  ModelAngles out;
  out.q2_rad = wrap_angle(m.beta2_rad - g4 + g5 + dot(m.bend_q2_rad));
  double outer = wrap_angle(m.beta3_rad - g3 + g5 + dot(m.bend_q3_rad));
  if (m.terms.unit2 && s.valid[2]) {
    const double g2 = s.gamma_rad[2] + lever(s, 2, m.offset_m[2]);
    outer = circular_mean(outer, wrap_angle(m.beta3_unit2_rad - g2 + g5 + dot(m.bend_q3_unit2_rad)));
  }
  out.q3_rad = wrap_angle(outer - out.q2_rad);
  return out;
}

PoseModel fit_pose_model(const std::vector<ModelSample>& samples, const PoseModelTerms& terms,
                         const PoseModelParams& params, int skip_part) {
  // Training samples and their weights: every rest and every steady slew
  // phase is one vote, however long.
  std::vector<const ModelSample*> train;
  std::map<int, int> group_size;
  for (const auto& s : samples) {
    if (s.kind == ModelSample::Kind::kMoving || !complete(s) || (skip_part >= 0 && s.part == skip_part)) continue;
    train.push_back(&s);
    ++group_size[s.group];
  }
  bool any_rest = false;
  for (const auto* s : train) any_rest = any_rest || s->kind == ModelSample::Kind::kRest;
  if (!any_rest) throw std::runtime_error("pose model: no rest to fit the offsets on");
  const bool use_u2 = terms.unit2;
  // The votes: a rest is one row per equation, its samples' median (the
  // regressors hold still with the boom); a slew is one vote spread over its
  // samples (the lever arms' regressors change along it). Right-hand sides
  // unwrapped about the first sample's.
  struct Vote {
    Equation e;
    double weight = 1.0;
  };
  std::vector<Vote> votes;
  {
    const double ref_l = eq_lift(*train.front()).rhs, ref_o = eq_outer(*train.front(), 3).rhs;
    std::optional<double> ref_u2;
    std::map<int, std::array<std::vector<Equation>, 3>> rest_rows;
    for (const auto* s : train) {
      std::array<std::optional<Equation>, 3> eqs{eq_lift(*s), eq_outer(*s, 3), std::nullopt};
      if (use_u2 && s->valid[2]) {
        eqs[2] = eq_outer(*s, 2);
        if (!ref_u2) ref_u2 = eqs[2]->rhs;
      }
      const std::array<double, 3> refs{ref_l, ref_o, ref_u2.value_or(0.0)};
      for (size_t k = 0; k < 3; ++k) {
        if (!eqs[k]) continue;
        eqs[k]->rhs = refs[k] + wrap_angle(eqs[k]->rhs - refs[k]);
        if (s->kind == ModelSample::Kind::kRest)
          rest_rows[s->group][k].push_back(*eqs[k]);
        else
          votes.push_back({*eqs[k], 1.0 / static_cast<double>(group_size[s->group])});
      }
    }
    for (auto& [group, per_eq] : rest_rows)
      for (auto& rows : per_eq) {
        if (rows.empty()) continue;
        Equation e;
        std::vector<double> rhs;
        for (const auto& r : rows) {
          e.row += r.row / static_cast<double>(rows.size());
          rhs.push_back(r.rhs);
        }
        std::nth_element(rhs.begin(), rhs.begin() + static_cast<long>(rhs.size() / 2), rhs.end());
        e.rhs = rhs[rhs.size() / 2];
        votes.push_back({e, 1.0});
      }
  }

  Vec x = Vec::Zero();
  x(kBeta2) = eq_lift(*train.front()).rhs;
  x(kBeta3) = x(kBeta3u2) = eq_outer(*train.front(), 3).rhs;
  const double huber = params.huber_deg * kDeg;
  for (int it = 0; it < std::max(1, params.irls_iterations); ++it) {
    Mat ata = Mat::Zero();
    Vec atb = Vec::Zero();
    for (const Vote& v : votes) {
      const double a = std::abs(v.e.row.dot(x) - v.e.rhs);
      const double robust = it == 0 || a <= huber ? 1.0 : huber / a;
      ata += (v.weight * robust) * v.e.row * v.e.row.transpose();
      atb += (v.weight * robust * v.e.rhs) * v.e.row;
    }
    // Priors (in units of one vote), and terms left out held at 0.
    constexpr double kFixed = 1e12;
    const double p_off = 1.0 / std::pow(params.prior_offset_m / (0.02 * kDeg), 2);  // 0.02 deg per vote
    const double p_bend = 1.0 / std::pow(params.prior_bend_deg / 0.02, 2);
    for (int k : {kP3, kP4, kP5})
      for (int c = 0; c < 3; ++c) ata(k + c, k + c) += terms.lever_arms ? p_off : kFixed;
    for (int c = 0; c < 3; ++c) ata(kP2 + c, kP2 + c) += terms.lever_arms && use_u2 ? p_off : kFixed;
    for (int base : {kB2, kB3, kB3u2}) {
      const bool u2_block = base == kB3u2;
      ata(base, base) += terms.bend_inner && (!u2_block || use_u2) ? p_bend : kFixed;
      ata(base + 1, base + 1) += terms.bend_outer && (!u2_block || use_u2) ? p_bend : kFixed;
    }
    if (!use_u2) ata(kBeta3u2, kBeta3u2) += kFixed;
    for (int k : {kBeta2, kBeta3, kBeta3u2}) ata(k, k) += 1e-9;
    x = ata.ldlt().solve(atb);
  }
  PoseModel m = unpack(x, terms);
  for (size_t j = 0; j < 2; ++j) {
    m.bend_f_min[j] = m.bend_f_max[j] = train.front()->bend[j];
    for (const auto* s : train) {
      m.bend_f_min[j] = std::min(m.bend_f_min[j], s->bend[j]);
      m.bend_f_max[j] = std::max(m.bend_f_max[j], s->bend[j]);
    }
  }
  return m;
}

HeldOutScore heldout_score(const std::vector<ModelSample>& samples, const PoseModelTerms& terms,
                           const PoseModelParams& params) {
  HeldOutScore out;
  out.terms = terms;
  std::set<int> parts;
  for (const auto& s : samples)
    if (s.part >= 0) parts.insert(s.part);
  // Each part's rest poses, for the extrapolation figure.
  std::map<int, std::pair<Eigen::Vector2d, Eigen::Vector2d>> rest_range;  // part -> (min, max) of (q2, q2+q3)
  for (const auto& s : samples) {
    if (s.kind != ModelSample::Kind::kRest || s.part < 0) continue;
    const Eigen::Vector2d v(s.q2_ref_rad, s.q2_ref_rad + s.q3_ref_rad);
    auto it = rest_range.find(s.part);
    if (it == rest_range.end())
      rest_range[s.part] = {v, v};
    else {
      it->second.first = it->second.first.cwiseMin(v);
      it->second.second = it->second.second.cwiseMax(v);
    }
  }
  double s2 = 0, s3 = 0, sx = 0;
  size_t n = 0, nx = 0;
  for (int part : parts) {
    PoseModel m;
    try {
      m = fit_pose_model(samples, terms, params, part);
    } catch (const std::runtime_error&) {
      continue;
    }
    // Is this part's rest outside the others' rest poses (by a degree)?
    bool outside = false;
    if (const auto mine = rest_range.find(part); mine != rest_range.end()) {
      Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
      for (const auto& [p, r] : rest_range)
        if (p != part) {
          lo = lo.cwiseMin(r.first);
          hi = hi.cwiseMax(r.second);
        }
      outside = (mine->second.first.array() < lo.array() - kDeg).any() ||
                (mine->second.second.array() > hi.array() + kDeg).any();
    }
    ++out.parts;
    if (outside) ++out.extrapolation_parts;
    double part_sq = 0;
    size_t part_n = 0;
    for (const auto& s : samples) {
      if (s.part != part || !complete(s)) continue;
      const ModelAngles q = evaluate(m, s, s.bend);
      const double e2 = wrap_angle(q.q2_rad - s.q2_ref_rad) / kDeg;
      const double e3 = wrap_angle(q.q3_rad - s.q3_ref_rad) / kDeg;
      s2 += e2 * e2;
      s3 += e3 * e3;
      part_sq += e2 * e2 + e3 * e3;
      ++part_n;
      ++n;
      if (outside) {
        sx += e2 * e2 + e3 * e3;
        ++nx;
      }
      if (s.in_slew) out.slew_max_deg = std::max({out.slew_max_deg, std::abs(e2), std::abs(e3)});
    }
    if (part_n > 0) out.part_ms_deg2[part] = part_sq / static_cast<double>(part_n);
  }
  out.samples = n;
  if (n > 0) {
    out.lift_rmse_deg = std::sqrt(s2 / static_cast<double>(n));
    out.transfer_rmse_deg = std::sqrt(s3 / static_cast<double>(n));
  }
  if (nx > 0) out.extrapolation_rmse_deg = std::sqrt(sx / static_cast<double>(nx));
  if (n == 0) out.lift_rmse_deg = out.transfer_rmse_deg = std::numeric_limits<double>::infinity();
  return out;
}

PartGain paired_part_gain(const HeldOutScore& before, const HeldOutScore& after) {
  PartGain g;
  std::vector<double> d;
  for (const auto& [part, ms] : before.part_ms_deg2)
    if (const auto it = after.part_ms_deg2.find(part); it != after.part_ms_deg2.end()) d.push_back(ms - it->second);
  g.parts = d.size();
  if (d.empty()) return g;
  double sum = 0;
  for (double x : d) sum += x;
  g.mean_deg2 = sum / static_cast<double>(d.size());
  if (d.size() < 2) {
    g.standard_error_deg2 = std::numeric_limits<double>::infinity();
    return g;
  }
  double ss = 0;
  for (double x : d) ss += (x - g.mean_deg2) * (x - g.mean_deg2);
  g.standard_error_deg2 = std::sqrt(ss / static_cast<double>(d.size() - 1) / static_cast<double>(d.size()));
  return g;
}

std::optional<size_t> choose_next_term(const HeldOutScore& current, const std::vector<TermCandidate>& round,
                                       const PoseModelParams& params, std::vector<std::string>& steps) {
  std::vector<size_t> order(round.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return round[a].score.score() < round[b].score.score(); });
  char line[300];
  for (size_t i : order) {
    const TermCandidate& c = round[i];
    if (!(c.score.score() < (1.0 - params.min_gain) * current.score())) {
      std::snprintf(line, sizeof line, "%s not kept: held-out lift + transfer %.3f -> %.3f deg (needs %.0f %% less)",
                    c.name.c_str(), current.score(), c.score.score(), params.min_gain * 100.0);
      steps.push_back(line);
      return std::nullopt;  // the rest score worse still
    }
    const PartGain gain = paired_part_gain(current, c.score);
    if (params.one_standard_error && !gain.beyond_chance()) {
      std::snprintf(line, sizeof line,
                    "%s not kept: held-out lift + transfer %.3f -> %.3f deg, but its gain over the %zu parts "
                    "(%.4f deg^2 a part) is within one standard error (%.4f)",
                    c.name.c_str(), current.score(), c.score.score(), gain.parts, gain.mean_deg2,
                    gain.standard_error_deg2);
      steps.push_back(line);
      continue;
    }
    std::snprintf(line, sizeof line, "%s kept: held-out lift + transfer %.3f -> %.3f deg", c.name.c_str(),
                  current.score(), c.score.score());
    steps.push_back(line);
    return i;
  }
  return std::nullopt;
}

bool keep_gyro_correction(const HeldOutScore& with, const HeldOutScore& without, GyroDecision rule, double min_gain) {
  if (rule == GyroDecision::kMustHelp) return with.score() < (1.0 - min_gain) * without.score();
  if (!(with.score() > (1.0 + min_gain) * without.score())) return true;
  return !paired_part_gain(with, without).beyond_chance();  // the parts fare better without
}

ModelSelection select_pose_model(const std::vector<ModelSample>& samples, const PoseModelTerms& allowed,
                                 const PoseModelParams& params) {
  ModelSelection sel;
  HeldOutScore current = heldout_score(samples, sel.chosen, params);
  sel.tried.push_back(current);
  using Flag = bool PoseModelTerms::*;
  const std::array<std::pair<Flag, const char*>, 4> candidates{{{&PoseModelTerms::lever_arms, "lever arms"},
                                                                {&PoseModelTerms::bend_inner, "inner-boom bending"},
                                                                {&PoseModelTerms::bend_outer, "outer-boom bending"},
                                                                {&PoseModelTerms::unit2, "unit 2"}}};
  for (;;) {
    std::vector<TermCandidate> round;
    for (const auto& [flag, name] : candidates) {
      if (!(allowed.*flag) || sel.chosen.*flag) continue;
      PoseModelTerms t = sel.chosen;
      t.*flag = true;
      round.push_back({heldout_score(samples, t, params), name});
      sel.tried.push_back(round.back().score);
    }
    const std::optional<size_t> kept = choose_next_term(current, round, params, sel.steps);
    if (!kept) break;
    sel.chosen = round[*kept].score.terms;
    current = round[*kept].score;
  }
  return sel;
}

}  // namespace boomsense::pose
