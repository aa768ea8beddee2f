// The joint-angle model calib pose fits and its held-out choice of terms
// (pose_model.hpp), on synthetic drives with known offsets, bending and
// clamp offsets.
#include "boomsense/pose/pose_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "boomsense/pose/joint_angles.hpp"

namespace bp = boomsense::pose;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Truth {
  double beta2 = -87.6 * kDeg, beta3 = -177.2 * kDeg;
  Eigen::Vector2d bend_q2 = Eigen::Vector2d::Zero(), bend_q3 = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector3d, 7> offset_m = bp::zero_offsets();  // what the gammas carry uncorrected
  double noise_deg = 0.02;
};

// A drive of `parts` parts: a rest at a drawn pose, then a slew with the boom
// still (lever gradients from the slew rate; odd parts slew the other way),
// then motion. The gammas are
// what eqs. 8 and 9 with the truth's terms imply. `per_phase` samples 0.01 s
// apart per phase (the selection's tests: fewer, its folds refit the model
// many times and under ASan each sample costs).
std::vector<bp::ModelSample> drive(const Truth& t, int parts, uint32_t seed, int per_phase = 200) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> q2d(-5, 45), q3d(-160, -70), rate(0.2, 0.6);
  std::normal_distribution<double> n(0.0, t.noise_deg * kDeg);
  std::vector<bp::ModelSample> out;
  double time = 0;
  for (int p = 0; p < parts; ++p) {
    const double q2 = q2d(rng) * kDeg, q3 = q3d(rng) * kDeg, w = rate(rng);
    for (int phase = 0; phase < 3; ++phase) {
      for (int i = 0; i < per_phase; ++i, time += 0.01) {
        bp::ModelSample s;
        s.t_s = time;
        s.part = p;
        s.q2_ref_rad = q2;
        s.q3_ref_rad = q3;
        s.bend = bp::bend_regressors(q2, q3);
        const double w2 = phase == 1 ? w * w : 0.0;
        const double w_signed = phase == 1 ? (p % 2 == 0 ? w : -w) : 0.0;
        for (int k = 2; k <= 5; ++k) {
          s.valid[static_cast<size_t>(k)] = true;
          // A metre of clamp offset along e1 moves the angle by w^2 / g (rad);
          // across the boom, by one sign per slew direction (the low-pass
          // turning the sideways acceleration into the plane).
          s.lever_rad_per_m[static_cast<size_t>(k)] = {w2 / 9.81 * (k == 5 ? 0.5 : 1.0), 0.3 * w2 / 9.81,
                                                       0.5 * w_signed / 9.81};
        }
        const auto lev = [&](int k) {
          const auto& g = s.lever_rad_per_m[static_cast<size_t>(k)];
          const Eigen::Vector3d& o = t.offset_m[static_cast<size_t>(k)];
          return g[0] * o.x() + g[1] * o.y() + g[2] * o.z();
        };
        const double b2 = t.bend_q2.dot(Eigen::Vector2d(s.bend[0], s.bend[1]));
        const double b3 = t.bend_q3.dot(Eigen::Vector2d(s.bend[0], s.bend[1]));
        // The gammas carry the clamps' error (-lever * offset: the model adds it back).
        s.gamma_rad[5] = 0.3 - lev(5) + n(rng);
        s.gamma_rad[4] = t.beta2 - q2 + s.gamma_rad[5] + lev(5) - lev(4) + b2 + n(rng);
        s.gamma_rad[3] = t.beta3 - (q2 + q3) + s.gamma_rad[5] + lev(5) - lev(3) + b3 + n(rng);
        s.gamma_rad[2] = s.gamma_rad[3] + 0.7 + n(rng) * 5;
        s.kind = phase == 0 ? bp::ModelSample::Kind::kRest
                            : phase == 1 ? bp::ModelSample::Kind::kSlew : bp::ModelSample::Kind::kMoving;
        s.group = phase == 0 ? p : 1000 + p;
        s.in_slew = phase == 1;
        out.push_back(s);
      }
    }
  }
  return out;
}

}  // namespace

TEST(PoseModel, GivenADriveWithBendingWhenFittedWithTheTermsThenTheTruthIsRecovered) {
  Truth t;
  t.bend_q2 = Eigen::Vector2d(0.15, -0.1) * kDeg;
  t.bend_q3 = Eigen::Vector2d(-0.1, 0.2) * kDeg;
  const auto samples = drive(t, 12, 1);
  bp::PoseModelTerms terms;
  terms.bend_inner = terms.bend_outer = true;
  const bp::PoseModel m = bp::fit_pose_model(samples, terms, bp::PoseModelParams{});
  EXPECT_NEAR(m.beta2_rad / kDeg, t.beta2 / kDeg, 0.03);
  EXPECT_NEAR(m.beta3_rad / kDeg, t.beta3 / kDeg, 0.03);
  EXPECT_NEAR(m.bend_q2_rad.x() / kDeg, 0.15, 0.04);
  EXPECT_NEAR(m.bend_q3_rad.y() / kDeg, 0.2, 0.04);
}

TEST(PoseModel, GivenPosesBeyondTheDrivesThenTheBendingIsHeldAtTheEndOfTheFittedRange) {
  Truth t;
  t.bend_q3 = Eigen::Vector2d(0.0, 0.3) * kDeg;
  const auto samples = drive(t, 10, 9);
  bp::PoseModelTerms terms;
  terms.bend_outer = true;
  const bp::PoseModel m = bp::fit_pose_model(samples, terms, bp::PoseModelParams{});
  double lo = 1, hi = -1;
  for (const auto& s : samples)
    if (s.kind != bp::ModelSample::Kind::kMoving) lo = std::min(lo, s.bend[1]), hi = std::max(hi, s.bend[1]);
  EXPECT_EQ(m.bend_f_min[1], lo);
  EXPECT_EQ(m.bend_f_max[1], hi);
  ASSERT_GT(lo, 0.1);  // the drive's outer boom never stood steeper than about 84 deg
  // Inside the range the line; below it the value at its lower end.
  const auto outer = [&](double f_outer) {
    const auto q = bp::evaluate(m, samples.front(), {samples.front().bend[0], f_outer});
    return q.q2_rad + q.q3_rad;
  };
  const double slope = (outer(hi) - outer(lo)) / (hi - lo);
  EXPECT_NEAR(slope / kDeg, 0.3, 0.05);
  EXPECT_NEAR(outer(0.5 * (lo + hi)), 0.5 * (outer(lo) + outer(hi)), 1e-12);
  EXPECT_EQ(outer(lo - 0.1), outer(lo));
  EXPECT_EQ(outer(-1.0), outer(lo));
  EXPECT_EQ(outer(hi + 0.01), outer(hi));
}

TEST(PoseModel, GivenClampOffsetsThenTheLeverArmsAreFittedFromTheSlews) {
  Truth t;
  t.offset_m[3] = {0.12, 0.0, 0.0};
  t.offset_m[4] = {-0.08, 0.0, 0.0};
  const auto samples = drive(t, 10, 2);
  bp::PoseModelTerms terms;
  terms.lever_arms = true;
  const bp::PoseModel m = bp::fit_pose_model(samples, terms, bp::PoseModelParams{});
  // What the slews see: each unit's lever along its gradient, less unit 5's.
  const auto seen = [&](int k) {
    const auto& p = m.offset_m[static_cast<size_t>(k)];
    const auto& p5 = m.offset_m[5];
    return (p.x() + 0.3 * p.y()) - (0.5 * p5.x() + 0.3 * p5.y());
  };
  EXPECT_NEAR(seen(3), 0.12, 0.02);
  EXPECT_NEAR(seen(4), -0.08, 0.02);
  // and in a slew the model's angles hold
  double worst = 0;
  for (const auto& s : samples) {
    if (s.kind != bp::ModelSample::Kind::kSlew) continue;
    const auto q = bp::evaluate(m, s, s.bend);
    worst = std::max({worst, std::abs(bp::wrap_angle(q.q2_rad - s.q2_ref_rad)), std::abs(bp::wrap_angle(q.q3_rad - s.q3_ref_rad))});
  }
  EXPECT_LT(worst / kDeg, 0.12);
}

TEST(PoseModel, GivenAClampOffsetAcrossTheBoomThenItIsFittedFromSlewsBothWays) {
  Truth t;
  t.offset_m[4] = {0.0, 0.0, 0.09};
  const auto samples = drive(t, 10, 5);
  bp::PoseModelTerms terms;
  terms.lever_arms = true;
  const bp::PoseModel m = bp::fit_pose_model(samples, terms, bp::PoseModelParams{});
  // Unit 4's offset across the boom less unit 5's (the lift sees the two).
  EXPECT_NEAR(m.offset_m[4].z() - m.offset_m[5].z(), 0.09, 0.015);
  double worst = 0, worst_without = 0;
  bp::PoseModel without = m;
  without.offset_m = bp::zero_offsets();
  for (const auto& s : samples) {
    if (s.kind != bp::ModelSample::Kind::kSlew) continue;
    worst = std::max(worst, std::abs(bp::evaluate(m, s, s.bend).q2_rad - s.q2_ref_rad));
    worst_without = std::max(worst_without, std::abs(bp::evaluate(without, s, s.bend).q2_rad - s.q2_ref_rad));
  }
  EXPECT_LT(worst / kDeg, 0.1);
  EXPECT_GT(worst_without / kDeg, 0.2);  // the offset matters in these slews
}

TEST(PoseModel, GivenBendingThenTheHeldOutSelectionKeepsItAndGivenNoneItKeepsTheOffsetsAlone) {
  Truth bent;
  bent.bend_q2 = Eigen::Vector2d(0.3, 0.0) * kDeg;
  bent.bend_q3 = Eigen::Vector2d(0.0, -0.3) * kDeg;
  bp::PoseModelTerms allowed;
  allowed.bend_inner = allowed.bend_outer = allowed.lever_arms = true;
  const auto sel = bp::select_pose_model(drive(bent, 12, 3, 50), allowed, bp::PoseModelParams{});
  EXPECT_TRUE(sel.chosen.bend_inner || sel.chosen.bend_outer) << sel.chosen.describe();
  EXPECT_FALSE(sel.chosen.lever_arms) << sel.chosen.describe();
  EXPECT_LT(sel.tried.back().score(), sel.tried.front().score());
  const auto plain = bp::select_pose_model(drive(Truth{}, 12, 4, 50), allowed, bp::PoseModelParams{});
  EXPECT_FALSE(plain.chosen.bend_inner || plain.chosen.bend_outer || plain.chosen.lever_arms)
      << plain.chosen.describe();
  ASSERT_FALSE(plain.steps.empty());
  EXPECT_NE(plain.steps.back().find("not kept"), std::string::npos) << plain.steps.back();
}

TEST(PoseModel, GivenARestThatDisagreesThenItIsOneVoteAndTheOffsetsHold) {
  auto samples = drive(Truth{}, 9, 5);
  for (auto& s : samples)  // part 4's rest: a tool still swinging, 0.5 deg off
    if (s.part == 4 && s.kind == bp::ModelSample::Kind::kRest) s.gamma_rad[4] += 0.5 * kDeg;
  const bp::PoseModel m = bp::fit_pose_model(samples, bp::PoseModelTerms{}, bp::PoseModelParams{});
  EXPECT_NEAR(m.beta2_rad / kDeg, Truth{}.beta2 / kDeg, 0.02);
}

TEST(PoseModel, GivenNoRestThenTheFitSaysSo) {
  auto samples = drive(Truth{}, 3, 6);
  for (auto& s : samples)
    if (s.kind == bp::ModelSample::Kind::kRest) s.kind = bp::ModelSample::Kind::kMoving;
  EXPECT_THROW((void)bp::fit_pose_model(samples, bp::PoseModelTerms{}, bp::PoseModelParams{}), std::runtime_error);
}

TEST(PoseModel, HeldOutScoresEveryPartAndNamesTheExtrapolatedOnes) {
  const auto samples = drive(Truth{}, 8, 7);
  const bp::HeldOutScore s = bp::heldout_score(samples, bp::PoseModelTerms{}, bp::PoseModelParams{});
  EXPECT_EQ(s.parts, 8u);
  EXPECT_GE(s.extrapolation_parts, 1u);  // the extreme poses' parts
  EXPECT_LT(s.lift_rmse_deg, 0.05);
  EXPECT_LT(s.transfer_rmse_deg, 0.06);
}

TEST(Envelope, FlagsEstimatesOutsideThePosesAndFasterSlews) {
  bp::CalibratedEnvelope e;
  e.known = true;
  e.q2_min_rad = 10 * kDeg;
  e.q2_max_rad = 40 * kDeg;
  e.q3_min_rad = -150 * kDeg;
  e.q3_max_rad = -90 * kDeg;
  e.slew_rate_max_radps = 20 * kDeg;
  EXPECT_FALSE(bp::check_envelope(e, 25 * kDeg, -120 * kDeg, 10 * kDeg).q2);
  EXPECT_FALSE(bp::check_envelope(e, 42 * kDeg, -120 * kDeg, 10 * kDeg).q2);  // within the 3 deg margin
  EXPECT_TRUE(bp::check_envelope(e, 45 * kDeg, -120 * kDeg, 10 * kDeg).q2);
  EXPECT_FALSE(bp::check_envelope(e, 45 * kDeg, -120 * kDeg, 10 * kDeg).q3);
  EXPECT_TRUE(bp::check_envelope(e, 25 * kDeg, -160 * kDeg, 10 * kDeg).q3);
  const auto fast = bp::check_envelope(e, 25 * kDeg, -120 * kDeg, 30 * kDeg);
  EXPECT_TRUE(fast.q2 && fast.q3);
  EXPECT_FALSE(bp::check_envelope(bp::CalibratedEnvelope{}, 90 * kDeg, 0, 1).q2);  // unknown: nothing flagged
}

TEST(PoseModel, PairedPartGainIsTheMeanAndStandardErrorOfTheCommonPartsDifferences) {
  bp::HeldOutScore before, after;
  before.part_ms_deg2 = {{0, 0.05}, {1, 0.04}, {2, 0.06}, {3, 0.10}};
  after.part_ms_deg2 = {{0, 0.04}, {1, 0.03}, {2, 0.05}, {5, 0.01}};  // part 3 failed, part 5 only here
  const bp::PartGain g = bp::paired_part_gain(before, after);
  EXPECT_EQ(g.parts, 3u);
  EXPECT_NEAR(g.mean_deg2, 0.01, 1e-12);
  EXPECT_NEAR(g.standard_error_deg2, 0.0, 1e-12);  // the same gain on every part
  // One part wins big, the others lose a little: positive on average, but
  // within one standard error.
  after.part_ms_deg2 = {{0, 0.051}, {1, 0.041}, {2, 0.061}, {3, 0.02}};
  const bp::PartGain h = bp::paired_part_gain(before, after);
  EXPECT_EQ(h.parts, 4u);
  EXPECT_GT(h.mean_deg2, 0.0);
  EXPECT_GT(h.standard_error_deg2, h.mean_deg2);
  bp::HeldOutScore one;
  one.part_ms_deg2 = {{0, 0.01}};
  EXPECT_TRUE(std::isinf(bp::paired_part_gain(before, one).standard_error_deg2));
}

TEST(PoseModel, GivenBendingOnEveryPartThenTheGainIsBeyondOneStandardError) {
  Truth bent;
  bent.bend_q2 = Eigen::Vector2d(0.3, 0.0) * kDeg;
  bp::PoseModelTerms with_bend;
  with_bend.bend_inner = true;
  const auto samples = drive(bent, 12, 8, 50);
  const bp::PartGain g = bp::paired_part_gain(bp::heldout_score(samples, bp::PoseModelTerms{}, bp::PoseModelParams{}),
                                              bp::heldout_score(samples, with_bend, bp::PoseModelParams{}));
  EXPECT_EQ(g.parts, 12u);
  EXPECT_GT(g.mean_deg2, g.standard_error_deg2);
}

namespace {
// A held-out score whose per-part mean squared errors are `parts` and whose
// lift + transfer score is `score` (split evenly).
bp::HeldOutScore scored(double score, std::map<int, double> parts) {
  bp::HeldOutScore s;
  s.lift_rmse_deg = s.transfer_rmse_deg = score / 2.0;
  s.part_ms_deg2 = std::move(parts);
  s.parts = s.part_ms_deg2.size();
  return s;
}
}  // namespace

TEST(PoseModel, GivenABestTermThatWinsByOnePartThenTheNextThatWinsOnEveryPartIsKept) {
  const bp::HeldOutScore current = scored(0.150, {{0, 0.05}, {1, 0.05}, {2, 0.05}, {3, 0.05}});
  std::vector<bp::TermCandidate> round{// All of its gain from part 0: the best score, within one standard error.
                                       {scored(0.100, {{0, 0.001}, {1, 0.051}, {2, 0.051}, {3, 0.051}}), "lucky"},
                                       // A smaller gain, on every part alike.
                                       {scored(0.120, {{0, 0.045}, {1, 0.045}, {2, 0.045}, {3, 0.045}}), "steady"},
                                       // No gain.
                                       {scored(0.149, {{0, 0.05}, {1, 0.05}, {2, 0.05}, {3, 0.05}}), "idle"}};
  std::vector<std::string> steps;
  const auto kept = bp::choose_next_term(current, round, bp::PoseModelParams{}, steps);
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(round[*kept].name, "steady");
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_NE(steps[0].find("lucky not kept"), std::string::npos) << steps[0];
  EXPECT_NE(steps[0].find("within one standard error"), std::string::npos) << steps[0];
  EXPECT_NE(steps[1].find("steady kept"), std::string::npos) << steps[1];

  // Without the one-standard-error rule the best score is kept.
  bp::PoseModelParams plain;
  plain.one_standard_error = false;
  steps.clear();
  EXPECT_EQ(round[*bp::choose_next_term(current, round, plain, steps)].name, "lucky");

  // None lowers the score by min_gain: nothing kept, and that is said once.
  const std::vector<bp::TermCandidate> flat{{scored(0.149, {{0, 0.05}}), "idle"},
                                            {scored(0.160, {{0, 0.06}}), "worse"}};
  steps.clear();
  EXPECT_FALSE(bp::choose_next_term(current, flat, bp::PoseModelParams{}, steps).has_value());
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_NE(steps[0].find("idle not kept"), std::string::npos) << steps[0];
}

TEST(PoseModel, GivenAGyroCorrectionThePartsScoreAsATieThenOnlyTheVetoRuleKeepsIt) {
  const bp::HeldOutScore without = scored(0.184, {{0, 0.017}, {1, 0.017}, {2, 0.017}, {3, 0.017}});
  const bp::HeldOutScore tie = scored(0.187, {{0, 0.016}, {1, 0.019}, {2, 0.016}, {3, 0.019}});
  EXPECT_FALSE(bp::keep_gyro_correction(tie, without, bp::GyroDecision::kMustHelp, 0.02));
  EXPECT_TRUE(bp::keep_gyro_correction(tie, without, bp::GyroDecision::kVetoOnly, 0.02));
  // Worse by more than 2 %, but by one part only: within chance, kept.
  const bp::HeldOutScore one_bad = scored(0.200, {{0, 0.030}, {1, 0.016}, {2, 0.016}, {3, 0.016}});
  EXPECT_TRUE(bp::keep_gyro_correction(one_bad, without, bp::GyroDecision::kVetoOnly, 0.02));
  // Worse on every part: vetoed by both rules.
  const bp::HeldOutScore worse = scored(0.200, {{0, 0.020}, {1, 0.020}, {2, 0.020}, {3, 0.020}});
  EXPECT_FALSE(bp::keep_gyro_correction(worse, without, bp::GyroDecision::kVetoOnly, 0.02));
  EXPECT_FALSE(bp::keep_gyro_correction(worse, without, bp::GyroDecision::kMustHelp, 0.02));
  // Better by 2 % or more: kept by both.
  const bp::HeldOutScore better = scored(0.170, {{0, 0.015}, {1, 0.015}, {2, 0.015}, {3, 0.015}});
  EXPECT_TRUE(bp::keep_gyro_correction(better, without, bp::GyroDecision::kMustHelp, 0.02));
  EXPECT_TRUE(bp::keep_gyro_correction(better, without, bp::GyroDecision::kVetoOnly, 0.02));
}
