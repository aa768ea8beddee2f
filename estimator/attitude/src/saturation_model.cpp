#include "boomsense/attitude/saturation_model.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace boomsense::attitude {
namespace {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;

// What a finished clipped episode hid: the signed area between the true
// signal and the clip level (units * s) and the variance of that estimate.
struct ClipLoss {
  double area = 0.0;
  double var = 0.0;
};

// Follows one axis through clipped episodes (improved variant's saturation
// model, docs/attitude.md). Inside an episode the true signal is beyond the
// level, with the clip's sign. The crossings into and out of the clip are
// placed by extrapolating the last sample before and the first sample after
// it with their slopes s_in, s_out (towards the clip, >= 0), and the hidden
// part is taken as the cubic through both crossings with those slopes,
// x(u) = u (T - u) (a + b u), whose area is (s_in + s_out) T^2 / 12.
// Returns it one sample after the episode ends (the exit slope needs it),
// with the variance (rel_sd * area)^2. The slopes come from the two samples
// beside each crossing; for a steep signal (an accelerometer struck: it may
// jump into the clip within one sample) each is at least the jump over the
// crossing step divided by that step. A body's rotation rate is smooth at
// the sample rate, and for the gyroscope that bound made BROAD worse.
// x_prev, x_prev2: the two samples before x, dt_prev_s the step between them.
ClipLoss track_clip(ClipTrack& c, double t_s, double dt_s, double x, double x_prev, double x_prev2, double dt_prev_s,
                    double threshold, double rel_sd, bool steep) {
  const double bound = steep ? 1.0 : 0.0;
  ClipLoss loss;
  if (c.exit_sign != 0) {
    const double sgn = c.exit_sign;
    // steep: the signal left the level within the exit step, so its slope
    // there was at least d_out / dt_exit.
    const double s_out = std::max({0.0, sgn * (x_prev - x) / dt_s, bound * c.d_out / c.dt_exit_s});
    const double back = s_out > 0.0 ? std::min(c.d_out / s_out, c.dt_exit_s) : 0.5 * c.dt_exit_s;
    const double T = std::max(0.0, c.t_exit_s - back - c.t_in_s);
    // A long episode with steep crossings would extrapolate without bound;
    // the hidden peak is taken as at most the level again (the true signal
    // within twice the range), i.e. at most the area of that parabola.
    loss.area = sgn * std::min((c.slope_in + s_out) * T * T / 12.0, 2.0 / 3.0 * c.level * T);
    const double sd = rel_sd * loss.area;
    loss.var = sd * sd;
    c.exit_sign = 0;
  }
  const std::int8_t sign_now = x >= threshold ? 1 : (x <= -threshold ? -1 : 0);
  if (c.sign != 0 && sign_now != c.sign) {
    c.exit_sign = c.sign;
    c.t_exit_s = t_s;
    c.dt_exit_s = dt_s;
    c.d_out = std::max(0.0, c.level - c.sign * x);
    c.sign = 0;
  }
  if (c.sign == 0 && sign_now != 0) {
    const double sgn = sign_now;
    c.sign = sign_now;
    c.level = sgn * x;
    // steep: it crossed the level within this step, so its slope there was
    // at least d_in / dt.
    const double d_in = std::max(0.0, c.level - sgn * x_prev);
    const double slope_prev = dt_prev_s > 0.0 ? (x_prev - x_prev2) / dt_prev_s : 0.0;
    c.slope_in = std::max({0.0, sgn * slope_prev, bound * d_in / dt_s});
    const double fwd = c.slope_in > 0.0 ? std::min(d_in / c.slope_in, dt_s) : 0.5 * dt_s;
    c.t_in_s = t_s - dt_s + fwd;
  } else if (c.sign != 0) {
    c.level = std::max(c.level, c.sign * x);
  }
  return loss;
}

}  // namespace

ClipLosses track_clips(SaturationState& state, const SaturationParams& params, double t_s, double dt_s,
                       const Vector3& gyro_radps, const Vector3& accel_mps2, const Matrix3& R_lp_sensor) {
  ClipLosses losses;
  state.tracking = false;
  const Matrix3& R = R_lp_sensor;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto e = static_cast<Eigen::Index>(i);
    GyroClipTrack& gc = state.gyro_clip[i];
    if (gc.clip.sign != 0 || gc.clip.exit_sign != 0 || std::abs(gyro_radps[e]) >= params.gyro_saturation_radps) {
      const bool was_clipped = gc.clip.sign != 0;
      const ClipLoss lg =
          track_clip(gc.clip, t_s, dt_s, gyro_radps[e], state.gyro_prev_radps[e], state.gyro_prev2_radps[e],
                     state.dt_prev_s, params.gyro_saturation_radps, params.clip_rel_sd, false);
      if (!was_clipped && gc.clip.sign != 0) gc.R_lp_sensor_in = R;
      state.tracking |= gc.clip.sign != 0 || gc.clip.exit_sign != 0;
      if (lg.var > 0.0) {
        // The hidden rotation is spread over the episode: take it about the
        // axis as it was half-way, expressed in today's sensor frame.
        const Eigen::AngleAxisd since_in(Matrix3(R.transpose() * gc.R_lp_sensor_in));
        const Vector3 axis = Eigen::AngleAxisd(0.5 * since_in.angle(), since_in.axis()) * Vector3::Unit(e);
        losses.rotation_rad += lg.area * axis;
        losses.rotation_cov_rad2 += lg.var * (axis * axis.transpose());
      }
    }
    ClipTrack& ac = state.accel_clip[i];
    if (ac.sign != 0 || ac.exit_sign != 0 || std::abs(accel_mps2[e]) >= params.accel_saturation_mps2) {
      const ClipLoss la =
          track_clip(ac, t_s, dt_s, accel_mps2[e], state.accel_prev_mps2[e], state.accel_prev2_mps2[e],
                     state.dt_prev_s, params.accel_saturation_mps2, params.clip_rel_sd, true);
      state.tracking |= ac.sign != 0 || ac.exit_sign != 0;
      losses.accel_area_mps[e] = la.area;
      losses.accel_area_var[e] = la.var;
    }
  }
  return losses;
}

void propagate_lowpass_error(LowpassError& error, double w, double zeta, double dt_s, double tau_s,
                             double negligible_var) {
  // Per axis: e_rate' = a e_rate - w^2 dt e, e' = e + dt e_rate',
  // a = 1 - 2 zeta w dt (the low-pass's semi-implicit Euler step).
  const double w2 = w * w;
  const double a = 1.0 - 2.0 * zeta * w * dt_s;
  const double f00 = 1.0 - w2 * dt_s * dt_s;
  const double f01 = dt_s * a;
  const double f10 = -w2 * dt_s;
  const double f11 = a;
  const Matrix3 s00 = error.var;
  const Matrix3 s01 = error.cov;
  const Matrix3 s11 = error.rate_var;
  error.var = f00 * f00 * s00 + (2.0 * f00 * f01) * s01 + f01 * f01 * s11;
  error.cov = f00 * f10 * s00 + (f00 * f11 + f01 * f10) * s01 + f01 * f11 * s11;
  error.rate_var = f10 * f10 * s00 + (2.0 * f10 * f11) * s01 + f11 * f11 * s11;
  if (error.var.trace() + tau_s * tau_s * error.rate_var.trace() < negligible_var) error = LowpassError{};
}

}  // namespace boomsense::attitude
