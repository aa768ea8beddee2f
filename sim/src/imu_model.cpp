#include "boomsense/sim/imu_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "boomsense/protocol/frame.hpp"

namespace boomsense::sim {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

int16_t saturate(double lsb) {
  const double r = std::nearbyint(lsb);
  return static_cast<int16_t>(std::clamp(r, -32768.0, 32767.0));
}

Eigen::Vector3d bias(const std::array<std::array<double, 3>, 3>& c, double dt) {
  Eigen::Vector3d b;
  for (int i = 0; i < 3; ++i) {
    const auto& k = c[static_cast<size_t>(i)];
    b[i] = k[0] + k[1] * dt + k[2] * dt * dt;
  }
  return b;
}

Eigen::Matrix3d draw_gain(double gain_sigma, double cross_sigma, Rng& rng) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = (r == c) ? 1.0 + rng.normal(0.0, gain_sigma) : rng.normal(0.0, cross_sigma);
  }
  return m;
}
}  // namespace

double ThermalModel::at(double t_s) const {
  return settle_degC + (start_degC - settle_degC) * std::exp(-std::max(0.0, t_s) / time_constant_s);
}

Eigen::Vector3d ImuErrors::accel_bias_mps2(double temp_degC) const {
  const double d = temp_degC - reference_temp_degC;
  return bias(accel_bias_coef, d) +
         Eigen::Vector3d(accel_bias_cubic[0], accel_bias_cubic[1], accel_bias_cubic[2]) * d * d * d;
}
Eigen::Vector3d ImuErrors::gyro_bias_radps(double temp_degC) const {
  const double d = temp_degC - reference_temp_degC;
  return bias(gyro_bias_coef, d) +
         Eigen::Vector3d(gyro_bias_cubic[0], gyro_bias_cubic[1], gyro_bias_cubic[2]) * d * d * d;
}

Butterworth2::Butterworth2(double fc, double fs) {
  if (!(fc > 0.0) || fc >= fs / 2.0) return;  // off
  const double K = std::tan(std::numbers::pi * fc / fs);
  const double norm = 1.0 / (1.0 + std::sqrt(2.0) * K + K * K);
  b0_ = K * K * norm;
  b1_ = 2.0 * b0_;
  b2_ = b0_;
  a1_ = 2.0 * (K * K - 1.0) * norm;
  a2_ = (1.0 - std::sqrt(2.0) * K + K * K) * norm;
  pass_ = false;
}

double Butterworth2::step(double x) {
  if (pass_) return x;
  if (!started_) {  // steady state at x (unit DC gain)
    z2_ = (b2_ - a2_) * x;
    z1_ = (1.0 - b0_) * x;
    started_ = true;
  }
  const double y = b0_ * x + z1_;
  z1_ = b1_ * x - a1_ * y + z2_;
  z2_ = b2_ * x - a2_ * y;
  return y;
}

ImuErrors draw_imu_errors(const ImuParams& p, Rng& rng) {
  ImuErrors e;
  e.accel_gain = draw_gain(p.gain_sigma, p.cross_axis_sigma, rng);
  e.gyro_gain = draw_gain(p.gain_sigma, p.cross_axis_sigma, rng);
  for (auto& axis : e.accel_bias_coef) {
    axis = {rng.normal(0.0, p.accel_bias_sigma_mps2), rng.uniform(-1.0, 1.0) * p.accel_bias_slope_max_mps2_per_degC,
            rng.uniform(-1.0, 1.0) * p.accel_bias_curvature_max_mps2_per_degC2};
  }
  for (auto& axis : e.gyro_bias_coef) {
    axis = {rng.normal(0.0, p.gyro_bias_sigma_degps) * kDeg,
            rng.uniform(-1.0, 1.0) * p.gyro_bias_slope_max_degps_per_degC * kDeg,
            rng.uniform(-1.0, 1.0) * p.gyro_bias_curvature_max_degps_per_degC2 * kDeg};
  }
  for (size_t a = 0; a < 3; ++a) {
    e.accel_bias_cubic[a] = rng.uniform(-1.0, 1.0) * p.accel_bias_cubic_max_mps2_per_degC3;
    e.gyro_bias_cubic[a] = rng.uniform(-1.0, 1.0) * p.gyro_bias_cubic_max_degps_per_degC3 * kDeg;
    e.accel_gain_tempco[a] = rng.uniform(-1.0, 1.0) * p.accel_gain_tempco_max_per_degC;
    e.gyro_gain_tempco[a] = rng.uniform(-1.0, 1.0) * p.gyro_gain_tempco_max_per_degC;
    e.accel_nonlinearity[a] = rng.uniform(-1.0, 1.0) * p.accel_nonlinearity;
    e.gyro_nonlinearity[a] = rng.uniform(-1.0, 1.0) * p.gyro_nonlinearity;
  }
  const double g_sens = p.gyro_g_sensitivity_degps_per_g * kDeg / protocol::kGravity_mps2;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) e.gyro_g_sensitivity(r, c) = rng.uniform(-1.0, 1.0) * g_sens;
  }
  e.dlpf_accel_hz = p.dlpf_accel_hz;
  e.dlpf_gyro_hz = p.dlpf_gyro_hz;
  e.reference_temp_degC = p.reference_temp_degC;
  e.accel_noise_mps2 = p.accel_noise_mps2;
  e.gyro_noise_radps = p.gyro_noise_degps * kDeg;
  e.temp_noise_degC = p.temp_noise_degC;
  e.accel_turn_on_sigma_mps2 = p.accel_turn_on_sigma_mps2;
  return e;
}

int16_t quantise_accel(double accel_mps2) {
  return saturate(accel_mps2 / protocol::kGravity_mps2 * protocol::kAccelLsbPerG);
}
int16_t quantise_gyro(double rate_radps) { return saturate(rate_radps / kDeg * protocol::kGyroLsbPerDegps); }
int16_t quantise_temp(double temp_degC) {
  return saturate((temp_degC - protocol::kTempOffsetDegC) * protocol::kTempLsbPerDegC);
}

Mpu6050Model::Mpu6050Model(const ImuErrors& errors, uint64_t noise_seed) : errors_(errors), rng_(noise_seed) {
  if (errors_.accel_turn_on_sigma_mps2 > 0.0) {
    // A stream of its own: the noise stays what it was without the shift.
    Rng turn_on(noise_seed ^ 0x7a4e5f1c9b3d2e81ULL);
    for (int i = 0; i < 3; ++i) turn_on_bias_[i] = turn_on.normal(0.0, errors_.accel_turn_on_sigma_mps2);
  }
  for (size_t i = 0; i < 3; ++i) {
    dlpf_[i] = Butterworth2(errors_.dlpf_accel_hz, errors_.sample_rate_hz);
    dlpf_[i + 3] = Butterworth2(errors_.dlpf_gyro_hz, errors_.sample_rate_hz);
  }
}

RawImuSample Mpu6050Model::measure(const SensorTruth& truth) {
  const Eigen::Vector3d f(truth.specific_force_mps2[0], truth.specific_force_mps2[1], truth.specific_force_mps2[2]);
  const Eigen::Vector3d w(truth.angular_rate_radps[0], truth.angular_rate_radps[1], truth.angular_rate_radps[2]);
  const double temp = truth.die_temp_degC;
  const double dT = temp - errors_.reference_temp_degC;
  // Full scales at the section 1 configuration (+-8 g, +-500 deg/s).
  constexpr double kAccelFs = 32768.0 / protocol::kAccelLsbPerG * protocol::kGravity_mps2;
  constexpr double kGyroFs = 32768.0 / protocol::kGyroLsbPerDegps * kDeg;
  Eigen::Vector3d fm = errors_.accel_gain * f;
  Eigen::Vector3d wm = errors_.gyro_gain * w + errors_.gyro_g_sensitivity * f;
  for (int i = 0; i < 3; ++i) {
    const auto a = static_cast<size_t>(i);
    fm[i] *= 1.0 + errors_.accel_gain_tempco[a] * dT;
    wm[i] *= 1.0 + errors_.gyro_gain_tempco[a] * dT;
    const double xf = f[i] / kAccelFs, xw = w[i] / kGyroFs;
    fm[i] += errors_.accel_nonlinearity[a] * kAccelFs * xf * xf * xf;
    wm[i] += errors_.gyro_nonlinearity[a] * kGyroFs * xw * xw * xw;
  }
  fm += errors_.accel_bias_mps2(temp) + turn_on_bias_;
  wm += errors_.gyro_bias_radps(temp);
  RawImuSample s;
  for (int i = 0; i < 3; ++i) {
    const auto a = static_cast<size_t>(i);
    // The sense element and converter span the largest range (+-16 g, +-2000
    // deg/s); the +-8 g setting scales the digital output, which clips at
    // int16 after the digital filter.
    const double fa = dlpf_[a].step(std::clamp(fm[i], -2.0 * kAccelFs, 2.0 * kAccelFs));
    s.accel_raw[a] = quantise_accel(fa + rng_.normal(0.0, errors_.accel_noise_mps2));
  }
  for (int i = 0; i < 3; ++i) {
    const auto a = static_cast<size_t>(i);
    const double wa = dlpf_[a + 3].step(std::clamp(wm[i], -4.0 * kGyroFs, 4.0 * kGyroFs));
    s.gyro_raw[a] = quantise_gyro(wa + rng_.normal(0.0, errors_.gyro_noise_radps));
  }
  s.temp_raw = quantise_temp(temp + rng_.normal(0.0, errors_.temp_noise_degC));
  return s;
}

}  // namespace boomsense::sim
