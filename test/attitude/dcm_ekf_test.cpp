// Behaviour of the DCM-based attitude EKF (both variants), driven by the
// simulator of imu_sim.hpp.
#include "boomsense/attitude/dcm_ekf.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include "imu_sim.hpp"

// Counts heap allocations so a test can assert that update() makes none.
// (GCC takes the malloc/free pair of a replaced operator new/delete for a
// mismatch; it is the standard way to replace them.)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace boomsense::attitude {
namespace {

using test::angle_deg;
using test::ImuSim;
using test::SimSample;

constexpr double kDt = 1.0 / 285.0;
constexpr double kDegToRad = 0.017453292519943295;

Params params_for(Variant v) { return v == Variant::kPaper ? paper_params() : improved_params(); }

class EachVariant : public ::testing::TestWithParam<Variant> {};
INSTANTIATE_TEST_SUITE_P(Attitude, EachVariant, ::testing::Values(Variant::kPaper, Variant::kImproved),
                         [](const ::testing::TestParamInfo<Variant>& param_info) {
                           return std::string(to_string(param_info.param));
                         });

// Directions spread over the sphere (Fibonacci lattice).
std::vector<Vector3> sphere_directions(int n) {
  std::vector<Vector3> dirs;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(1.0 - z * z);
    dirs.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return dirs;
}

TEST_P(EachVariant, StillUnitConvergesToTrueUpFromAnyStart) {
  // GIVEN a still unit tilted 30 deg about x and 20 deg about y
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(30 * kDegToRad, Vector3::UnitX()) * Eigen::AngleAxisd(20 * kDegToRad, Vector3::UnitY()))
          .toRotationMatrix();
  for (const Vector3& start : sphere_directions(12)) {
    ImuSim sim(R);
    DcmEkf filter(params_for(GetParam()));
    SimSample s = sim.step(0.0);
    filter.update(0.0, s.gyro_radps, s.accel_mps2);
    // WHEN the filter starts from an arbitrary up vector (state overwritten)
    State st = filter.state();
    st.up = start;
    filter.set_state(st);
    Output out;
    // 100 Hz: this test runs 12 starts x 2 variants, also under ASan.
    for (int i = 1; i <= static_cast<int>(60.0 / 0.01); ++i) {
      s = sim.step(i * 0.01);
      out = filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
    }
    // THEN within 60 s it reads the true up to 0.1 deg, and the bias stays ~0
    EXPECT_LT(angle_deg(out.up, s.up_true), 0.1) << "start " << start.transpose();
    EXPECT_LT(out.gyro_bias_radps.norm(), 0.2 * kDegToRad) << "start " << start.transpose();
    EXPECT_NEAR(out.up.norm(), 1.0, 1e-12);
  }
}

TEST_P(EachVariant, EstimatesGyroBiasOnRotatingUnit) {
  // GIVEN a unit that keeps turning about changing axes, gyro biased
  ImuSim sim;
  sim.gyro_bias_radps = Vector3(0.5, -0.4, 0.3) * kDegToRad;
  sim.rate_radps = [](double t) {
    return Vector3(0.6 * std::sin(0.31 * t), 0.5 * std::sin(0.23 * t + 1.0), 0.4 * std::cos(0.17 * t));
  };
  DcmEkf filter(params_for(GetParam()));
  Output out;
  double max_late_error_deg = 0.0;
  const double t_end_s = 600.0;
  const double dt_s = 0.01;  // 100 Hz keeps this long run quick under ASan
  for (int i = 0; i <= static_cast<int>(t_end_s / dt_s); ++i) {
    const SimSample s = sim.step(i * dt_s);
    out = filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
    ASSERT_FALSE(out.at_rest) << "t=" << s.t_s;
    if (s.t_s > t_end_s - 60.0) max_late_error_deg = std::max(max_late_error_deg, angle_deg(out.up, s.up_true));
  }
  // THEN every bias component is found to 0.05 deg/s, and up stays right
  EXPECT_LT((out.gyro_bias_radps - sim.gyro_bias_radps).cwiseAbs().maxCoeff(), 0.05 * kDegToRad)
      << out.gyro_bias_radps.transpose() / kDegToRad;
  EXPECT_LT(max_late_error_deg, 0.2);
}

TEST(AttitudeImproved, EstimatesGyroBiasAtRestWithinSeconds) {
  // GIVEN a still unit whose gyroscope reads a 0.5 deg/s bias
  ImuSim sim;
  sim.gyro_bias_radps = Vector3(0.3, -0.5, 0.2) * kDegToRad;
  DcmEkf filter(improved_params());
  Output out;
  for (int i = 0; i <= static_cast<int>(10.0 / kDt); ++i) {
    const SimSample s = sim.step(i * kDt);
    out = filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
  }
  // THEN rest is detected and the whole bias (z too) is known to 0.01 deg/s
  EXPECT_TRUE(out.at_rest);
  EXPECT_LT((out.gyro_bias_radps - sim.gyro_bias_radps).cwiseAbs().maxCoeff(), 0.01 * kDegToRad);
}

TEST_P(EachVariant, ShrugsOffFiveGTransientAndReportsIt) {
  // GIVEN a still unit, level, knocked sideways at t = 10 s: 5 g for 50 ms,
  // then -5 g for 50 ms (it moves 12 cm and stops, as a boom does)
  ImuSim sim;
  sim.accel_world_mps2 = [](double t) {
    if (t >= 10.0 && t < 10.05) return Vector3(5.0 * ImuSim::kG, 0.0, 0.0);
    if (t >= 10.05 && t < 10.1) return Vector3(-5.0 * ImuSim::kG, 0.0, 0.0);
    return Vector3(Vector3::Zero());
  };
  DcmEkf filter(params_for(GetParam()));
  double max_error_deg = 0.0;
  double peak_transient_mps2 = 0.0;
  for (int i = 0; i <= static_cast<int>(20.0 / kDt); ++i) {
    const SimSample s = sim.step(i * kDt);
    const Output out = filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
    if (s.t_s > 9.0) max_error_deg = std::max(max_error_deg, angle_deg(out.up, s.up_true));
    peak_transient_mps2 = std::max(peak_transient_mps2, out.transient_accel_mps2.norm());
  }
  // THEN up moves by less than 2 deg (tilting 5 g into gravity would be 79 deg)
  EXPECT_LT(max_error_deg, 2.0);
  // AND the transient acceleration output carries the 5 g hit
  EXPECT_NEAR(peak_transient_mps2, 5.0 * ImuSim::kG, 0.05 * 5.0 * ImuSim::kG);
}

TEST(AttitudePaper, SaturatedAccelerometerGivesNoCorrection) {
  ImuSim sim;
  DcmEkf filter(paper_params());
  for (int i = 0; i < 1000; ++i) {
    const SimSample s = sim.step(i * kDt);
    filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
  }
  // GIVEN a level unit; WHEN the accelerometer reads +8 g on x (clipped)
  const Output out = filter.update(1000 * kDt, Vector3::Zero(), Vector3(8.0 * 9.81, 0.0, 9.81));
  // THEN the sample is predicted only and counted, up unchanged
  EXPECT_EQ(out.status, Status::kAccelSaturated);
  EXPECT_EQ(filter.state().accel_saturated, 1u);
  EXPECT_LT(angle_deg(out.up, Vector3::UnitZ()), 0.01);
}

TEST(AttitudePaper, ClippedGyroscopeInflatesUpCovariance) {
  DcmEkf filter(paper_params());
  for (int i = 0; i < 1000; ++i) filter.update(i * kDt, Vector3::Zero(), Vector3(0, 0, 9.81));
  const double var_before = filter.state().covariance(0, 0);
  const Output out = filter.update(1000 * kDt, Vector3(0.0, 0.0, 600 * kDegToRad), Vector3(0, 0, 9.81));
  EXPECT_EQ(out.status, Status::kGyroSaturated);
  EXPECT_EQ(filter.state().gyro_saturated, 1u);
  EXPECT_GT(filter.state().covariance(0, 0) + filter.state().covariance(1, 1), 10.0 * var_before);
}

// The MPU-6050 at its default ranges (+-8 g, +-500 deg/s) saturates each axis
// at full scale; the improved filter's defaults know those ranges.
constexpr double kAccelRange_mps2 = 8.0 * 9.81;
constexpr double kGyroRange_radps = 500.0 * kDegToRad;
SimSample clipped(SimSample s) {
  s.accel_mps2 = s.accel_mps2.cwiseMax(-kAccelRange_mps2).cwiseMin(kAccelRange_mps2);
  s.gyro_radps = s.gyro_radps.cwiseMax(-kGyroRange_radps).cwiseMin(kGyroRange_radps);
  return s;
}

// A strike along world x at t0: a half-sine of peak_g lasting lobe_s,
// rebounding as a half-sine of -peak_g / 5 lasting 5 lobe_s, so that the
// unit ends as it began (equal areas: no velocity change). Clipped at 8 g,
// the clip hides the top of the first lobe.
struct Strike {
  double peak_g = 0.0;
  double lobe_s = 0.0;
  Vector3 accel_mps2(double u) const {
    if (u >= 0.0 && u < lobe_s) return Vector3(peak_g * ImuSim::kG * std::sin(M_PI * u / lobe_s), 0.0, 0.0);
    if (u >= lobe_s && u < 6.0 * lobe_s) {
      return Vector3(-0.2 * peak_g * ImuSim::kG * std::sin(M_PI * (u - lobe_s) / (5.0 * lobe_s)), 0.0, 0.0);
    }
    return Vector3::Zero();
  }
};

// Largest error of up over [t0 - 1 s, t0 + 10 s] for a unit rocking +-10 deg
// about x at 0.2 Hz (so that the gyro-integrated frame turns while clipped),
// sampled at 1 kHz and struck at t0 = 20 s, the samples clipped or not.
double max_error_after_strike_deg(const Params& params, const Strike& strike, bool clip) {
  ImuSim sim;
  sim.rate_radps = [](double t) { return Vector3(10 * kDegToRad * 0.4 * M_PI * std::cos(0.4 * M_PI * t), 0.0, 0.0); };
  const double t0 = 20.0;
  sim.accel_world_mps2 = [t0, strike](double t) { return strike.accel_mps2(t - t0); };
  DcmEkf filter(params);
  double max_error_deg = 0.0;
  for (int i = 0; i <= 30000; ++i) {
    SimSample s = sim.step(i * 0.001);
    if (clip) s = clipped(s);
    const Output out = filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
    if (s.t_s > t0 - 1.0) max_error_deg = std::max(max_error_deg, angle_deg(out.up, s.up_true));
  }
  return max_error_deg;
}

TEST(AttitudeImproved, StrikeThatClipsTheAccelerometerMovesUpLittle) {
  // GIVEN a rocking unit knocked at 15 g for 12 ms: clipped for 8 ms, the
  // clip hides 0.34 m/s of its velocity change
  const Strike knock{15.0, 0.012};
  // (a filter told a wider range takes the clipped samples at face value;
  // with that range and no clipping it sees everything)
  Params unaware = improved_params();
  unaware.accel_saturation_mps2 = 100.0 * 9.81;
  const double unclipped_deg = max_error_after_strike_deg(unaware, knock, false);
  const double unaware_deg = max_error_after_strike_deg(unaware, knock, true);
  // WHEN the filter sees the clipped samples and knows the 8 g range
  const double clipped_deg = max_error_after_strike_deg(improved_params(), knock, true);
  // THEN up moves by less than 0.1 deg over the 10 s after it: the clip
  // costs under 0.02 deg, where it costs a filter that does not know it
  // four times the whole error
  EXPECT_LT(clipped_deg, 0.1);
  EXPECT_LT(clipped_deg, unclipped_deg + 0.02);
  EXPECT_LT(clipped_deg, 0.25 * unaware_deg);
}

TEST(AttitudeImproved, StrikeTooShortToResolveCostsNoMoreThanItsLowerBound) {
  // GIVEN a 30 g strike of 6 ms at 1 kHz: clipped for 5 samples, it shows
  // neither its shape nor its peak (what it hid is unknown: the clip level
  // is a lower bound)
  const Strike hit{30.0, 0.006};
  Params unaware = improved_params();
  unaware.accel_saturation_mps2 = 100.0 * 9.81;
  const double unaware_deg = max_error_after_strike_deg(unaware, hit, true);
  const double clipped_deg = max_error_after_strike_deg(improved_params(), hit, true);
  // THEN the filter does no worse than taking the lower bound, and up stays
  // within 1 deg
  EXPECT_LT(clipped_deg, unaware_deg);
  EXPECT_LT(clipped_deg, 1.0);
}

// A slew about x (horizontal) whose rate is a raised cosine peaking at
// peak_dps over 0.4 s from t0 (it turns the unit by 0.2 s * peak), gyro biased.
struct SlewRun {
  double hidden_deg = 0.0;       // rotation the 500 deg/s clip hides
  double error_after_deg = 0.0;  // error 50 ms after the slew
  double max_error_deg = 0.0;    // largest error from the slew on
  double error_late_deg = 0.0;   // error 10 s later
  double max_up_sd_deg = 0.0;    // largest sqrt(trace P_cc) from the slew on
};
SlewRun run_clipped_slew(const Params& params, double peak_dps) {
  ImuSim sim;
  const double t0 = 10.0;
  const double peak_radps = peak_dps * kDegToRad;
  sim.rate_radps = [=](double t) {
    const double u = t - t0;
    if (u < 0.0 || u > 0.4) return Vector3(Vector3::Zero());
    return Vector3(peak_radps * 0.5 * (1.0 - std::cos(2.0 * M_PI * u / 0.4)), 0.0, 0.0);
  };
  DcmEkf filter(params);
  SlewRun run;
  const double dt = 0.001;
  for (int i = 0; i <= 21000; ++i) {
    SimSample s = sim.step(i * dt);
    const double excess = s.gyro_radps.x() - kGyroRange_radps;
    if (excess > 0.0) run.hidden_deg += excess * dt / kDegToRad;
    s = clipped(s);
    const Output out = filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
    const double e = angle_deg(out.up, s.up_true);
    if (s.t_s >= t0) run.max_error_deg = std::max(run.max_error_deg, e);
    if (std::abs(s.t_s - (t0 + 0.45)) < 0.5 * dt) run.error_after_deg = e;
    if (s.t_s >= t0) {
      const double sd = std::sqrt(filter.state().covariance.topLeftCorner<3, 3>().trace()) / kDegToRad;
      run.max_up_sd_deg = std::max(run.max_up_sd_deg, sd);
    }
    run.error_late_deg = e;
  }
  return run;
}

TEST(AttitudeImproved, ClippedSlewErrorIsBoundedByTheRotationTheClipHid) {
  // GIVEN a slew peaking at 700 deg/s, clipped at 500
  const SlewRun run = run_clipped_slew(improved_params(), 700.0);
  Params unaware = improved_params();
  unaware.gyro_saturation_radps = 0.98 * 2000.0 * kDegToRad;
  const SlewRun blind = run_clipped_slew(unaware, 700.0);
  ASSERT_GT(run.hidden_deg, 10.0);
  // THEN right after it the error is a fraction of what the clip hid (a
  // filter unaware of the clip is off by all of it)
  EXPECT_LT(run.error_after_deg, 0.2 * run.hidden_deg);
  EXPECT_GT(blind.error_after_deg, 0.8 * run.hidden_deg);
  // AND at no time is it off by more than the clip hid
  EXPECT_LT(run.max_error_deg, run.hidden_deg + 0.5);
  // AND the up uncertainty it admits stays below what was hidden
  EXPECT_LT(run.max_up_sd_deg, run.hidden_deg);
  // AND 10 s later, the accelerometer has taken up the rest
  EXPECT_LT(run.error_late_deg, 0.5);
}

TEST_P(EachVariant, RejectsAndCountsNonFiniteInputWithoutPropagatingIt) {
  ImuSim sim;
  DcmEkf filter(params_for(GetParam()));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Output out;
  for (int i = 0; i < 2000; ++i) {
    SimSample s = sim.step(i * kDt);
    if (i % 100 == 50) s.accel_mps2.y() = nan;
    if (i % 100 == 70) s.gyro_radps.x() = std::numeric_limits<double>::infinity();
    const double t = (i % 100 == 90) ? nan : s.t_s;
    out = filter.update(t, s.gyro_radps, s.accel_mps2);
    if (i % 100 == 50 || i % 100 == 70 || i % 100 == 90) {
      EXPECT_EQ(out.status, Status::kRejectedNonFinite);
      EXPECT_EQ(out.transient_accel_mps2, Vector3::Zero());
    }
    ASSERT_TRUE(out.up.allFinite());
    ASSERT_TRUE(filter.state().covariance.allFinite());
  }
  EXPECT_EQ(filter.state().rejected_non_finite, 60u);
  EXPECT_LT(angle_deg(out.up, Vector3::UnitZ()), 0.05);
}

TEST_P(EachVariant, RejectsTimeThatDoesNotIncrease) {
  DcmEkf filter(params_for(GetParam()));
  filter.update(1.0, Vector3::Zero(), Vector3(0, 0, 9.81));
  EXPECT_EQ(filter.update(1.0, Vector3::Zero(), Vector3(0, 0, 9.81)).status, Status::kRejectedTime);
  EXPECT_EQ(filter.update(0.5, Vector3::Zero(), Vector3(0, 0, 9.81)).status, Status::kRejectedTime);
  EXPECT_EQ(filter.update(1.01, Vector3::Zero(), Vector3(0, 0, 9.81)).status, Status::kOk);
  EXPECT_EQ(filter.state().rejected_time, 2u);
}

TEST_P(EachVariant, GapReinitialisesUpFromAccelerometerAndKeepsBias) {
  // GIVEN a level unit with a learnt bias
  ImuSim sim;
  sim.gyro_bias_radps = Vector3(0.0, 0.0, 0.3 * kDegToRad);
  DcmEkf filter(params_for(GetParam()));
  for (int i = 0; i < static_cast<int>(20.0 / kDt); ++i) {
    const SimSample s = sim.step(i * kDt);
    filter.update(s.t_s, s.gyro_radps, s.accel_mps2);
  }
  const Vector3 bias = filter.state().gyro_bias_radps;
  // WHEN the stream resumes 5 s later with the unit turned on its side
  const Vector3 side(0.0, 1.0, 0.0);
  const Output out = filter.update(25.0, Vector3::Zero(), 9.81 * side);
  // THEN up jumps to the accelerometer at once, the bias is kept
  EXPECT_EQ(out.status, Status::kRestarted);
  EXPECT_EQ(filter.state().restarts, 1u);
  EXPECT_LT(angle_deg(out.up, side), 1e-9);
  EXPECT_EQ(out.gyro_bias_radps, bias);
}

TEST_P(EachVariant, IrregularSampleIntervalsTrackTheMotion) {
  // GIVEN a unit swinging +-40 deg about x at 0.5 Hz, sampled with steps of
  // 1 to 8 ms at random
  ImuSim sim;
  sim.rate_radps = [](double t) { return Vector3(40 * kDegToRad * M_PI * std::cos(M_PI * t), 0.0, 0.0); };
  DcmEkf filter(params_for(GetParam()));
  std::srand(7);
  double t = 0.0;
  double se = 0.0;
  int n = 0;
  while (t < 60.0) {
    const SimSample s = sim.step(t);
    const Output out = filter.update(t, s.gyro_radps, s.accel_mps2);
    if (t > 10.0) {
      se += std::pow(angle_deg(out.up, s.up_true), 2);
      ++n;
    }
    t += 0.001 + 0.007 * std::rand() / RAND_MAX;
  }
  // THEN the inclination error stays small (a gyro-only error would grow)
  EXPECT_LT(std::sqrt(se / n), 0.5);
}

TEST_P(EachVariant, RunInTwoHalvesWithStateRestoredEqualsOneRun) {
  // GIVEN one recorded motion with a transient
  ImuSim sim;
  sim.gyro_bias_radps = Vector3(0.01, -0.02, 0.005);
  sim.rate_radps = [](double t) { return Vector3(std::sin(t), 0.5 * std::cos(0.7 * t), 0.2); };
  sim.accel_world_mps2 = [](double t) { return Vector3(2.0 * std::sin(3.0 * t), 0.0, 0.0); };
  std::vector<SimSample> samples;
  for (int i = 0; i < 4000; ++i) samples.push_back(sim.step(i * kDt));

  DcmEkf whole(params_for(GetParam()));
  std::vector<Output> expected;
  for (const auto& s : samples) expected.push_back(whole.update(s.t_s, s.gyro_radps, s.accel_mps2));

  // WHEN the first half runs in one filter and the second in a new filter
  // given the first one's state
  DcmEkf first(params_for(GetParam()));
  for (std::size_t i = 0; i < samples.size() / 2; ++i) {
    first.update(samples[i].t_s, samples[i].gyro_radps, samples[i].accel_mps2);
  }
  DcmEkf second(params_for(GetParam()));
  second.set_state(first.state());
  // THEN every output of the second half is bit-for-bit the one-run output
  for (std::size_t i = samples.size() / 2; i < samples.size(); ++i) {
    const Output o = second.update(samples[i].t_s, samples[i].gyro_radps, samples[i].accel_mps2);
    ASSERT_EQ(o.up, expected[i].up) << i;
    ASSERT_EQ(o.gyro_bias_radps, expected[i].gyro_bias_radps) << i;
    ASSERT_EQ(o.transient_accel_mps2, expected[i].transient_accel_mps2) << i;
  }
}

// 3 s at 1 kHz, clipped as an MPU-6050 would: a slew about x peaking at
// 700 deg/s from 0.5 s, and a 15 g knock at 1.5 s.
std::vector<SimSample> clipped_episodes() {
  ImuSim sim;
  sim.gyro_bias_radps = Vector3(0.01, -0.02, 0.005);
  sim.rate_radps = [](double t) {
    const double u = t - 0.5;
    const double slew = (u < 0.0 || u > 0.4) ? 0.0 : 700.0 * kDegToRad * 0.5 * (1.0 - std::cos(2.0 * M_PI * u / 0.4));
    return Vector3(slew, 0.2 * std::sin(t), 0.1);
  };
  const Strike knock{15.0, 0.012};
  sim.accel_world_mps2 = [knock](double t) { return knock.accel_mps2(t - 1.5); };
  std::vector<SimSample> samples;
  for (int i = 0; i <= 3000; ++i) samples.push_back(clipped(sim.step(i * 0.001)));
  return samples;
}

TEST_P(EachVariant, StateRestoredInsideAClippedEpisodeContinuesExactly) {
  // GIVEN a recording with a clipped slew and a clipped knock
  const std::vector<SimSample> samples = clipped_episodes();
  DcmEkf whole(params_for(GetParam()));
  std::vector<Output> expected;
  std::vector<std::size_t> gyro_clipped;
  std::vector<std::size_t> accel_clipped;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const SimSample& s = samples[i];
    expected.push_back(whole.update(s.t_s, s.gyro_radps, s.accel_mps2));
    // (the filter takes an axis within 2 % of full scale as clipped)
    if (s.gyro_radps.cwiseAbs().maxCoeff() >= params_for(GetParam()).gyro_saturation_radps) gyro_clipped.push_back(i);
    if (s.accel_mps2.cwiseAbs().maxCoeff() >= params_for(GetParam()).accel_saturation_mps2) accel_clipped.push_back(i);
  }
  ASSERT_GT(gyro_clipped.size(), 100u);
  ASSERT_GT(accel_clipped.size(), 5u);
  EXPECT_EQ(whole.state().gyro_saturated, gyro_clipped.size());
  EXPECT_EQ(whole.state().accel_saturated, accel_clipped.size());
  // WHEN the run is cut inside each episode, at its last clipped sample, and
  // one and two samples later (the exit waits for its slope), and the rest
  // runs in a new filter given the first one's state
  std::vector<std::size_t> cuts;
  for (const auto* episode : {&gyro_clipped, &accel_clipped}) {
    cuts.push_back((*episode)[episode->size() / 2]);
    for (std::size_t k = 0; k < 3; ++k) cuts.push_back(episode->back() + k);
  }
  for (const std::size_t cut : cuts) {
    DcmEkf first(params_for(GetParam()));
    for (std::size_t i = 0; i <= cut; ++i) first.update(samples[i].t_s, samples[i].gyro_radps, samples[i].accel_mps2);
    DcmEkf second(params_for(GetParam()));
    second.set_state(first.state());
    // THEN every later output is bit-for-bit the one-run output
    for (std::size_t i = cut + 1; i < samples.size(); ++i) {
      const Output o = second.update(samples[i].t_s, samples[i].gyro_radps, samples[i].accel_mps2);
      ASSERT_EQ(o.up, expected[i].up) << "cut " << cut << " sample " << i;
      ASSERT_EQ(o.gyro_bias_radps, expected[i].gyro_bias_radps) << "cut " << cut << " sample " << i;
      ASSERT_EQ(o.status, expected[i].status) << "cut " << cut << " sample " << i;
    }
  }
}

TEST_P(EachVariant, UpdateAllocatesNothing) {
  ImuSim sim;
  sim.rate_radps = [](double t) { return Vector3(std::sin(t), 0.3, 0.0); };
  std::vector<SimSample> samples;
  for (int i = 0; i < 3000; ++i) samples.push_back(sim.step(i * kDt));
  // then, after a gap, clipped episodes on both sensors
  for (SimSample s : clipped_episodes()) {
    s.t_s += 20.0;
    samples.push_back(s);
  }
  DcmEkf filter(params_for(GetParam()));
  const long before = g_allocations.load();
  double sink = 0.0;
  for (const auto& s : samples) sink += filter.update(s.t_s, s.gyro_radps, s.accel_mps2).up.z();
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GT(filter.state().gyro_saturated, 0u);
  EXPECT_GT(filter.state().accel_saturated, 0u);
}

TEST(AttitudeVariant, ParsesAndNamesBothVariants) {
  Variant v{};
  ASSERT_TRUE(parse_variant("paper", v));
  EXPECT_EQ(v, Variant::kPaper);
  ASSERT_TRUE(parse_variant("improved", v));
  EXPECT_EQ(v, Variant::kImproved);
  EXPECT_FALSE(parse_variant("Paper", v));
  EXPECT_EQ(to_string(Variant::kPaper), "paper");
  EXPECT_EQ(to_string(Status::kAccelSaturated), "accelerometer saturated");
}

}  // namespace
}  // namespace boomsense::attitude
