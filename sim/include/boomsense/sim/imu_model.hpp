// MPU-6050 error model and die temperature dynamics. Host virtual packages
// may use it to turn SensorTruth into register values.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "boomsense/sim/motion_source.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/rng.hpp"

namespace boomsense::sim {

// First-order die temperature: T(t) = settle + (start - settle) e^{-t/tau}.
struct ThermalModel {
  double start_degC = 25.0;
  double settle_degC = 25.0;
  double time_constant_s = 600.0;
  double at(double t_s) const;
};

// A unit's errors, drawn once per unit. Measurement (before quantisation):
//   f_meas = DLPF(sat(diag(1 + k_a (T - T_ref)) accel_gain f + n3_a(f) + accel_bias(T))) + n_a,
//   w_meas = DLPF(sat(diag(1 + k_g (T - T_ref)) gyro_gain w + G f + n3_g(w) + gyro_bias(T))) + n_g,
// bias_i(T) = c0 + c1 dT + c2 dT^2 + c3 dT^3 per axis (dT = T - T_ref);
// n3_i(x) = nonlinearity_i FS (x_i / FS)^3 (cubic bow of the transfer curve);
// G: the gyroscope's linear-acceleration sensitivity; sat: the sensor's
// largest range (+-16 g, +-2000 deg/s; the configured +-8 g / +-500 deg/s
// clip at the int16 output after the filter); DLPF: the MPU-6050's digital low-pass (2nd-order Butterworth at the
// configured corner, on the unit's samples); n: white noise.
struct ImuErrors {
  Eigen::Matrix3d accel_gain = Eigen::Matrix3d::Identity();  // diagonal: scale, off: cross-axis
  Eigen::Matrix3d gyro_gain = Eigen::Matrix3d::Identity();
  std::array<std::array<double, 3>, 3> accel_bias_coef{};        // [axis][c0 m/s^2, c1 /degC, c2 /degC^2]
  std::array<std::array<double, 3>, 3> gyro_bias_coef{};         // [axis][c0 rad/s, ...]
  std::array<double, 3> accel_bias_cubic{};                      // c3, m/s^2/degC^3
  std::array<double, 3> gyro_bias_cubic{};                       // c3, rad/s/degC^3
  std::array<double, 3> accel_gain_tempco{};                     // 1/degC
  std::array<double, 3> gyro_gain_tempco{};                      // 1/degC
  Eigen::Matrix3d gyro_g_sensitivity = Eigen::Matrix3d::Zero();  // rad/s per m/s^2
  std::array<double, 3> accel_nonlinearity{};                    // share of full scale at full scale
  std::array<double, 3> gyro_nonlinearity{};
  double reference_temp_degC = 25.0;
  double accel_noise_mps2 = 0.0;
  double gyro_noise_radps = 0.0;
  double temp_noise_degC = 0.0;
  double accel_turn_on_sigma_mps2 = 0.0;  // each Mpu6050Model (a session's power-on) draws its own shift
  double dlpf_accel_hz = 0.0;  // 0: no digital low-pass
  double dlpf_gyro_hz = 0.0;
  double sample_rate_hz = 1000.0;

  Eigen::Vector3d accel_bias_mps2(double temp_degC) const;
  Eigen::Vector3d gyro_bias_radps(double temp_degC) const;
};

ImuErrors draw_imu_errors(const ImuParams& params, Rng& rng);

struct RawImuSample {
  std::array<int16_t, 3> accel_raw{};
  std::array<int16_t, 3> gyro_raw{};
  int16_t temp_raw = 0;
};

// Quantisation and saturation at the INTERFACES section 1 scales (+-8 g at
// 4096 LSB/g, +-500 deg/s at 65.5 LSB/(deg/s), T = raw/340 + 36.53):
// round to nearest, clamp to int16.
int16_t quantise_accel(double accel_mps2);
int16_t quantise_gyro(double rate_radps);
int16_t quantise_temp(double temp_degC);

// Second-order Butterworth low-pass (bilinear transform, prewarped corner),
// transposed direct form II; starts in steady state at its first input.
class Butterworth2 {
 public:
  Butterworth2() = default;
  Butterworth2(double corner_hz, double sample_rate_hz);
  double step(double x);

 private:
  double b0_ = 1, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0;
  double z1_ = 0, z2_ = 0;
  bool started_ = false, pass_ = true;
};

// Stateful when the DLPF is on: call measure() once per sample, in order.
class Mpu6050Model {
 public:
  Mpu6050Model(const ImuErrors& errors, uint64_t noise_seed);
  RawImuSample measure(const SensorTruth& truth);
  const ImuErrors& errors() const { return errors_; }
  // This power-on's zero-g shift (accel_turn_on_sigma_mps2; zero when 0).
  const Eigen::Vector3d& turn_on_bias_mps2() const { return turn_on_bias_; }

 private:
  ImuErrors errors_;
  Rng rng_;
  Eigen::Vector3d turn_on_bias_ = Eigen::Vector3d::Zero();
  std::array<Butterworth2, 6> dlpf_;  // ax ay az gx gy gz
};

}  // namespace boomsense::sim
