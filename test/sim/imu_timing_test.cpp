// MPU-6050 model (quantisation, saturation, temperature-dependent bias) and
// the units' clocks and network paths.
#include <cmath>
#include <map>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "boomsense/crane/config.hpp"
#include "boomsense/protocol/frame.hpp"
#include "boomsense/sim/imu_model.hpp"
#include "boomsense/sim/scene.hpp"
#include "boomsense/sim/session.hpp"

namespace bs = boomsense::sim;
namespace bp = boomsense::protocol;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

TEST(Mpu6050Quantisation, GivenSectionOneScalesWhenQuantisedThenRoundsAndSaturatesAtInt16) {
  EXPECT_EQ(bs::quantise_accel(9.81), 4096);
  EXPECT_EQ(bs::quantise_accel(-9.81 / 4096.0 * 2.6), -3);  // rounds to nearest
  EXPECT_EQ(bs::quantise_accel(8 * 9.81), 32767);           // +8 g is one LSB past the top
  EXPECT_EQ(bs::quantise_accel(-8 * 9.81), -32768);
  EXPECT_EQ(bs::quantise_accel(200.0), 32767);
  EXPECT_EQ(bs::quantise_accel(-200.0), -32768);
  EXPECT_EQ(bs::quantise_gyro(100 * kDeg), 6550);
  EXPECT_EQ(bs::quantise_gyro(400 * kDeg), 26200);
  EXPECT_EQ(bs::quantise_gyro(600 * kDeg), 32767);
  EXPECT_EQ(bs::quantise_gyro(-600 * kDeg), -32768);
  EXPECT_EQ(bs::quantise_temp(36.53), 0);
  EXPECT_EQ(bs::quantise_temp(25.0), -3920);
  // The round trip through the one named conversion is within half an LSB.
  EXPECT_NEAR(bp::accel_raw_to_mps2(bs::quantise_accel(3.3)), 3.3, 0.5 * 9.81 / 4096);
}

TEST(Mpu6050Model, GivenPerfectErrorsWhenMeasuringThenOnlyQuantisationRemains) {
  bs::ImuErrors perfect;
  bs::Mpu6050Model mpu(perfect, 1);
  bs::SensorTruth t;
  t.specific_force_mps2 = {0, 0, 9.81};
  t.angular_rate_radps = {0.1, -0.2, 0};
  t.die_temp_degC = 25.0;
  const auto raw = mpu.measure(t);
  EXPECT_EQ(raw.accel_raw[2], 4096);
  EXPECT_EQ(raw.gyro_raw[0], bs::quantise_gyro(0.1));
  EXPECT_EQ(raw.gyro_raw[1], bs::quantise_gyro(-0.2));
  EXPECT_EQ(raw.temp_raw, -3920);
  t.specific_force_mps2 = {120, -120, 0};  // a hard knock: saturates, never wraps
  const auto sat = mpu.measure(t);
  EXPECT_EQ(sat.accel_raw[0], 32767);
  EXPECT_EQ(sat.accel_raw[1], -32768);
}

TEST(Mpu6050Model, GivenATurnOnSigmaThenEachPowerOnHasItsOwnBiasAndTheNoiseIsUnchanged) {
  bs::ImuErrors e;
  e.accel_noise_mps2 = 0.05;
  bs::SensorTruth t;
  t.specific_force_mps2 = {0, 0, 9.81};
  t.die_temp_degC = 25.0;
  // Without it every power-on reads the same bias (the model before it).
  bs::Mpu6050Model plain(e, 11);
  EXPECT_EQ(plain.turn_on_bias_mps2(), Eigen::Vector3d::Zero());
  e.accel_turn_on_sigma_mps2 = 0.01;
  // Power-ons (sessions) differ by about the sigma per axis.
  double sum_sq = 0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const bs::Mpu6050Model m(e, 1000 + static_cast<uint64_t>(k));
    sum_sq += m.turn_on_bias_mps2().squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(sum_sq / (3.0 * n)), 0.01, 0.001);
  // A shift is what the readings carry; the noise stream is the one
  // without it (the earlier held-out sets stay what they were at sigma 0).
  bs::Mpu6050Model shifted(e, 11);
  const Eigen::Vector3d b = shifted.turn_on_bias_mps2();
  ASSERT_GT(b.norm(), 0.0);
  double mean_z_plain = 0, mean_z_shifted = 0;
  int same_noise = 0;
  for (int k = 0; k < 2000; ++k) {
    const auto rp = plain.measure(t);
    const auto rs = shifted.measure(t);
    mean_z_plain += bp::accel_raw_to_mps2(rp.accel_raw[2]) / 2000.0;
    mean_z_shifted += bp::accel_raw_to_mps2(rs.accel_raw[2]) / 2000.0;
    same_noise += rp.gyro_raw[0] == rs.gyro_raw[0] ? 1 : 0;
  }
  EXPECT_NEAR(mean_z_shifted - mean_z_plain, b.z(), 0.0015);
  EXPECT_EQ(same_noise, 2000);
}

TEST(Mpu6050Model, GivenDrawnErrorsWhenTemperatureSweptThenBiasesStayWithinIssueBounds) {
  const bs::ImuParams p;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    bs::Rng rng(seed);
    const auto e = bs::draw_imu_errors(p, rng);
    double accel_change = 0, gyro_change = 0;
    for (double temp = -25; temp <= 50; temp += 5) {
      accel_change = std::max(accel_change, (e.accel_bias_mps2(temp) - e.accel_bias_mps2(25)).cwiseAbs().maxCoeff());
      gyro_change = std::max(gyro_change, (e.gyro_bias_radps(temp) - e.gyro_bias_radps(25)).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(accel_change, 2.0);        // issue 3: up to about 2 m/s^2
    EXPECT_LT(gyro_change, 5.0 * kDeg);  // and a few deg/s over -25..+50 degC
    EXPECT_NEAR(e.accel_gain.diagonal().mean(), 1.0, 0.05);
  }
}

TEST(ThermalModel, GivenTimeConstantWhenTimePassesThenApproachesSettleExponentially) {
  const bs::ThermalModel m{-25.0, 60.0, 100.0};
  EXPECT_DOUBLE_EQ(m.at(0.0), -25.0);
  EXPECT_NEAR(m.at(100.0), 60.0 - 85.0 * std::exp(-1.0), 1e-12);
  EXPECT_NEAR(m.at(1e5), 60.0, 1e-9);
}

namespace {
struct Rows {
  std::map<uint32_t, std::vector<bp::RecordingRow>> by_serial;
  std::vector<bp::RecordingRow> all;
};

Rows generate(const bs::SimParams& p, double duration_s, uint64_t seed) {
  const auto crane =
      boomsense::crane::parse_crane_config("[units]\n1 = 11\n2 = 12\n3 = 13\n4 = 14\n5 = 15\n6 = 16\n", "t");
  const boomsense::crane::Kinematics k;
  bs::Scene scene(k, p, bs::build_programme(bs::ProgrammeKind::kStill, p, k, seed, duration_s), seed);
  const auto hw = bs::draw_hardware(p, crane, seed);
  bs::RecordingGenerator gen(p, hw, scene, seed, 0.0, duration_s, 1700000000LL * 1000000);
  Rows rows;
  bp::RecordingRow row;
  while (gen.next(row)) {
    rows.by_serial[row.frame.serial].push_back(row);
    rows.all.push_back(row);
  }
  return rows;
}
}  // namespace

TEST(UnitTiming, GivenSixUnitsWhenRecordedThenEachRunsAt1kHzOnItsOwnCrystalAndCounterWraps) {
  bs::SimParams p;
  p.timing.loss_probability = 0;
  const auto rows = generate(p, 20.0, 9);
  ASSERT_EQ(rows.by_serial.size(), 6u);
  const auto crane =
      boomsense::crane::parse_crane_config("[units]\n1 = 11\n2 = 12\n3 = 13\n4 = 14\n5 = 15\n6 = 16\n", "t");
  const auto hw = bs::draw_hardware(p, crane, 9);
  for (const auto& dev : hw.units) {
    const auto& r = rows.by_serial.at(dev.serial);
    EXPECT_NEAR(static_cast<double>(r.size()), 20000.0, 2.0);
    // Counter differences are ~1000 us modulo 2^32 (uint32 arithmetic).
    for (size_t i = 1; i < r.size(); ++i) {
      const uint32_t d = r[i].frame.device_us - r[i - 1].frame.device_us;
      ASSERT_GE(d, 1000u - static_cast<uint32_t>(p.timing.poll_jitter_us) - 1u);
      ASSERT_LE(d, 1000u + static_cast<uint32_t>(p.timing.poll_jitter_us) + 1u);
    }
    // Device time runs (1 + ppm) fast against the client's clock: the least-
    // squares slope of unwrapped counter over receive time shows the crystal.
    double sx = 0, sy = 0, sxx = 0, sxy = 0, device_s = 0;
    const auto n = static_cast<double>(r.size());
    for (size_t i = 0; i < r.size(); ++i) {
      if (i > 0) device_s += static_cast<uint32_t>(r[i].frame.device_us - r[i - 1].frame.device_us) * 1e-6;
      const double x = static_cast<double>(r[i].recv_time_us - r[0].recv_time_us) * 1e-6;
      sx += x, sy += device_s, sxx += x * x, sxy += x * device_s;
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    EXPECT_NEAR((slope - 1.0) * 1e6, dev.crystal_ppm, 3.0) << "unit " << dev.unit;
    EXPECT_LE(std::abs(dev.crystal_ppm), p.timing.crystal_ppm_max);
    // Units 1-4 are on Ethernet behind mini PCs: milliseconds off, more delay.
    const double lag_ms = static_cast<double>(r[100].recv_time_us - r[100].send_time_us) * 1e-3;
    if (dev.unit <= 4) {
      EXPECT_GT(std::abs(lag_ms), 0.3) << "unit " << dev.unit;
    } else {
      EXPECT_LT(std::abs(lag_ms), 0.5) << "unit " << dev.unit;
    }
  }
  // Rows are in arrival order.
  for (size_t i = 1; i < rows.all.size(); ++i) ASSERT_LE(rows.all[i - 1].recv_time_us, rows.all[i].recv_time_us);
}

TEST(UnitTiming, GivenCounterNearTopWhenRecordingThenUsecWrapsThroughZero) {
  bs::SimParams p;
  p.timing.random_power_on = 1;
  // Search a seed whose unit starts within 20 s of the wrap (deterministic).
  const auto crane = boomsense::crane::parse_crane_config("[units]\n1 = 11\n", "t");
  uint64_t seed = 0;
  for (uint64_t s = 1; s < 100000 && seed == 0; ++s) {
    const auto hw = bs::draw_hardware(p, crane, s);
    for (const auto& d : hw.units) {
      if (d.counter0_us > 0xFFFFFFFFu - 15000000u) seed = s;
    }
  }
  ASSERT_NE(seed, 0u);
  const auto rows = generate(p, 16.0, seed);
  bool wrapped = false;
  for (const auto& [serial, r] : rows.by_serial) {
    for (size_t i = 1; i < r.size(); ++i) wrapped |= r[i].frame.device_us < r[i - 1].frame.device_us;
  }
  EXPECT_TRUE(wrapped);
}

TEST(UnitTiming, GivenLossProbabilityWhenRecordingThenAboutThatShareIsMissing) {
  bs::SimParams p;
  p.timing.loss_probability = 0.01;
  const auto rows = generate(p, 10.0, 4);
  const double expected = 6 * 10000 * (1 - 0.01);
  EXPECT_NEAR(static_cast<double>(rows.all.size()), expected, 0.004 * 60000);
  EXPECT_LT(static_cast<double>(rows.all.size()), 59900.0);
}

TEST(Hardware, GivenTwoSessionSeedsThenTheUnitsAreTheSameAndOnlyTheirPowerOnDiffers) {
  bs::SimParams p;
  p.timing.random_power_on = 1;
  const auto crane =
      boomsense::crane::parse_crane_config("[units]\n1 = 11\n2 = 12\n3 = 13\n4 = 14\n5 = 15\n6 = 16\n", "t");
  const auto a = bs::draw_hardware(p, crane, 1);
  const auto b = bs::draw_hardware(p, crane, 2);
  for (size_t u = 0; u < a.units.size(); ++u) {
    EXPECT_EQ(a.units[u].crystal_ppm, b.units[u].crystal_ppm);
    EXPECT_EQ(a.units[u].errors.accel_bias_coef, b.units[u].errors.accel_bias_coef);
    EXPECT_TRUE(a.units[u].errors.accel_gain == b.units[u].errors.accel_gain);
    EXPECT_NE(a.units[u].counter0_us, b.units[u].counter0_us);
  }
  // Another crane: another hardware seed.
  p.session.hardware_seed = 2;
  const auto c = bs::draw_hardware(p, crane, 1);
  EXPECT_NE(a.units[0].crystal_ppm, c.units[0].crystal_ppm);
  EXPECT_NE(a.units[0].errors.accel_bias_coef, c.units[0].errors.accel_bias_coef);
}
