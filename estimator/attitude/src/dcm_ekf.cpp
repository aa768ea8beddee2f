#include "boomsense/attitude/dcm_ekf.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace boomsense::attitude {

namespace {

using Matrix3 = Eigen::Matrix3d;

// [v x]: the matrix with skew(v) * w == v.cross(w).
Matrix3 skew(const Vector3& v) {
  Matrix3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// exp([w x]) for a rotation vector w (Rodrigues):
// I + (sin t / t) [w x] + ((1 - cos t) / t^2) [w x]^2, t = |w|. Below 0.25 rad
// (any step at 1 kHz up to 14000 deg/s) the two factors come from their
// series, exact to 1e-9, which saves sin and cos.
Matrix3 rotation_from_vector(const Vector3& w) {
  const double t2 = w.squaredNorm();
  double a = 0.0;
  double b = 0.0;
  if (t2 < 0.0625) {
    a = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0));
    b = 0.5 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)));
  } else {
    const double t = std::sqrt(t2);
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const Matrix3 W = skew(w);
  Matrix3 R = b * (W * W);
  R += a * W;
  R.diagonal().array() += 1.0;
  return R;
}

bool finite(const Vector3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// Smallest variance kept on the diagonal so that no state is ever taken as
// exactly known (Hyyti's reference implementation does the same).
constexpr double kMinVariance = 1e-12;

// First-order low-pass gain for a step of dt_s with time constant tau_s
// (backward Euler: stable and rate-consistent for any step, no exp()).
double lowpass_gain(double dt_s, double tau_s) { return dt_s / (tau_s + dt_s); }

}  // namespace

std::string_view to_string(Variant variant) {
  switch (variant) {
    case Variant::kPaper: return "paper";
    case Variant::kImproved: return "improved";
  }
  return "unknown";
}

bool parse_variant(std::string_view text, Variant& variant) {
  if (text == "paper") {
    variant = Variant::kPaper;
    return true;
  }
  if (text == "improved") {
    variant = Variant::kImproved;
    return true;
  }
  return false;
}

std::string_view to_string(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kInitialised: return "initialised";
    case Status::kRestarted: return "restarted";
    case Status::kAccelSaturated: return "accelerometer saturated";
    case Status::kGyroSaturated: return "gyroscope saturated";
    case Status::kRejectedNonFinite: return "rejected: non-finite input";
    case Status::kRejectedTime: return "rejected: time not increasing";
  }
  return "unknown";
}

Params paper_params() {
  constexpr double kRefDt_s = 0.01;
  Params p;
  p.variant = Variant::kPaper;
  p.dcm_process_var_per_s = 0.1 * 0.1 * kRefDt_s * kRefDt_s / kRefDt_s;
  p.bias_process_var_radps2_per_s = 0.0001 * 0.0001 * kRefDt_s * kRefDt_s / kRefDt_s;
  p.initial_dcm_var = 1.0;
  p.initial_bias_var_radps2 = 0.1 * 0.1;
  p.accel_var_mps2sq_s = 0.5 * 0.5 * kRefDt_s;
  p.accel_var_gain_mps2_s = 10.0 * 10.0 * kRefDt_s;
  return p;
}

Params improved_params() { return Params{}; }

DcmEkf::DcmEkf(const Params& params) : params_(params) { reset(); }

void DcmEkf::reset() {
  state_ = State{};
  state_.covariance.topLeftCorner<3, 3>() = Matrix3::Identity() * params_.initial_dcm_var;
  state_.covariance.bottomRightCorner<3, 3>() = Matrix3::Identity() * params_.initial_bias_var_radps2;
}

void DcmEkf::initialise(double t_s, const Vector3& gyro_radps, const Vector3& accel_mps2, bool keep_bias) {
  const double norm = accel_mps2.norm();
  const bool saturated = accel_mps2.cwiseAbs().maxCoeff() >= params_.accel_saturation_mps2;
  // A still accelerometer reads +g along up (INTERFACES.md section 5), so the
  // normalised reading is the best first guess of c3.
  if (norm > 1e-3 * params_.gravity_mps2 && !saturated) state_.up = accel_mps2 / norm;
  if (!keep_bias) {
    state_.gyro_bias_radps.setZero();
    state_.covariance.setZero();
    state_.covariance.bottomRightCorner<3, 3>() = Matrix3::Identity() * params_.initial_bias_var_radps2;
  }
  state_.covariance.topLeftCorner<3, 3>() = Matrix3::Identity() * params_.initial_dcm_var;
  state_.covariance.topRightCorner<3, 3>().setZero();
  state_.covariance.bottomLeftCorner<3, 3>().setZero();
  state_.t_last_s = t_s;
  state_.initialised = true;

  state_.R_lp_sensor.setIdentity();
  state_.accel_lp_mps2 = accel_mps2;
  state_.accel_lp_rate_mps3.setZero();
  state_.rest_gyro_lp_radps = gyro_radps;
  state_.rest_accel_lp_mps2 = accel_mps2;
  state_.rest_time_s = 0.0;
  // The saturation model starts over, the new sample as the previous ones.
  state_.saturation = SaturationState{};
  state_.saturation.gyro_prev_radps = state_.saturation.gyro_prev2_radps = gyro_radps;
  state_.saturation.accel_prev_mps2 = state_.saturation.accel_prev2_mps2 = accel_mps2;
  state_.lp_error = LowpassError{};
}

// Prediction (Hyyti & Visala 2015, section 3, state model): the bottom row of
// the DCM evolves as dc3/dt = c3 x (w - b), the biases as a random walk.
// Paper: first-order step c3 + dt * c3 x (w - b). Improved: the exact rotation
// of c3 by -(w - b) dt (Rodrigues), which matters at 1000+ deg/s.
void DcmEkf::predict(double dt_s, const Vector3& omega_radps, const Matrix3& step_rotation) {
  const Vector3 c = state_.up;
  const bool paper = params_.variant == Variant::kPaper;
  // d c_next / d c. Improved: step_rotation = exp([w dt x]) turns the sensor
  // frame over the step; a vector fixed in the world turns the other way in
  // the sensor frame.
  // (transposeInPlace: GCC 12 takes Eigen's aliasing check of an assigned
  // transpose for a read of the uninitialised target under -O1.)
  Matrix3 A = step_rotation;
  if (paper) {
    A = Matrix3::Identity() - dt_s * skew(omega_radps);
  } else {
    A.transposeInPlace();
  }
  const Vector3 c_next = paper ? Vector3(c + dt_s * c.cross(omega_radps)) : Vector3(A * c);
  // d c_next / d b = -dt [c x] (c x (w - b) is linear in b); the improved
  // variant takes c at the middle of the step.
  const Vector3 c_mid = params_.variant == Variant::kPaper ? c : Vector3(0.5 * (c + c_next));
  const Matrix3 B = -dt_s * skew(c_mid);

  // P <- F P F^T + Q dt with F = [A B; 0 I], done by blocks.
  Matrix6& P = state_.covariance;
  const Matrix3 Pcc = P.topLeftCorner<3, 3>();
  const Matrix3 Pcb = P.topRightCorner<3, 3>();
  const Matrix3 Pbb = P.bottomRightCorner<3, 3>();
  const Matrix3 Pcb_new = A * Pcb + B * Pbb;
  Matrix3 Pcc_new = (A * Pcc + B * Pcb.transpose()) * A.transpose() + Pcb_new * B.transpose();
  Pcc_new.diagonal().array() += params_.dcm_process_var_per_s * dt_s;
  P.topLeftCorner<3, 3>() = Pcc_new;  // symmetrised in normalise()
  P.topRightCorner<3, 3>() = Pcb_new;
  P.bottomLeftCorner<3, 3>() = Pcb_new.transpose();
  P.bottomRightCorner<3, 3>().diagonal().array() += params_.bias_process_var_radps2_per_s * dt_s;

  state_.up = c_next;
}

// Accelerometer measurement (paper, measurement model): z = a / g = c3 + v,
// H = [I 0], R = r / g^2. The per-sample covariance is r_var_mps2sq * I,
// plus extra_var_mps2sq if given.
void DcmEkf::correct(const Vector3& z_mps2, double r_var_mps2sq, const Matrix3* extra_var_mps2sq) {
  const double g = params_.gravity_mps2;
  Matrix6& P = state_.covariance;
  const Vector3 innovation = z_mps2 / g - state_.up;
  Matrix3 S = P.topLeftCorner<3, 3>();
  S.diagonal().array() += r_var_mps2sq / (g * g);
  if (extra_var_mps2sq != nullptr) S += *extra_var_mps2sq * (1.0 / (g * g));
  const Matrix3 S_inv = S.inverse();
  const Eigen::Matrix<double, 6, 3> K = P.leftCols<3>() * S_inv;
  const Eigen::Matrix<double, 6, 1> dx = K * innovation;
  state_.up += dx.head<3>();
  state_.gyro_bias_radps += dx.tail<3>();
  // P <- P - K H P; H P is the top three rows of P.
  const Eigen::Matrix<double, 3, 6> HP = P.topRows<3>();
  P.noalias() -= K * HP;  // symmetrised in normalise()
}

// Normalisation of c3 and of its covariance (paper: the state is divided by
// its length, the covariance is mapped by the Jacobian J = (I - c c^T)/|c|
// of that division).
void DcmEkf::normalise() {
  const double len = state_.up.norm();
  const double inv_len = 1.0 / len;
  const Vector3 c = state_.up * inv_len;
  Matrix6& P = state_.covariance;
  // J M J^T with J = (I - c c^T)/|c| and M symmetric, expanded:
  // (M - c v^T - v c^T + (c.v) c c^T) / |c|^2 with v = M c.
  const Matrix3 M = 0.5 * (P.topLeftCorner<3, 3>() + P.topLeftCorner<3, 3>().transpose());
  const Vector3 v = M * c;
  const Matrix3 Pcc =
      (M - c * v.transpose() - v * c.transpose() + c.dot(v) * (c * c.transpose())) * (inv_len * inv_len);
  const Matrix3 Pcb = (P.topRightCorner<3, 3>() - c * (c.transpose() * P.topRightCorner<3, 3>())) * inv_len;
  P.topLeftCorner<3, 3>() = Pcc;
  P.topRightCorner<3, 3>() = Pcb;
  P.bottomLeftCorner<3, 3>() = Pcb.transpose();
  const Matrix3 Pbb = 0.5 * (P.bottomRightCorner<3, 3>() + P.bottomRightCorner<3, 3>().transpose());
  P.bottomRightCorner<3, 3>() = Pbb;
  for (int i = 0; i < 6; ++i) P(i, i) = std::max(P(i, i), kMinVariance);
  state_.up = c;
}

// Rest detection (after Laidig & Seel, VQF 2023, section on rest detection):
// the gyroscope and accelerometer stay close to their own low-passed values,
// and the low-passed rate is small, for rest_min_s. At rest the low-passed
// gyroscope is a direct measurement of the bias: z = b + v, H = [0 I].
void DcmEkf::update_rest(double dt_s, const Vector3& gyro_radps, const Vector3& accel_mps2, bool clipped) {
  const double k = lowpass_gain(dt_s, params_.rest_filter_tau_s);
  state_.rest_gyro_lp_radps += k * (gyro_radps - state_.rest_gyro_lp_radps);
  state_.rest_accel_lp_mps2 += k * (accel_mps2 - state_.rest_accel_lp_mps2);
  const double gyro_th2 = params_.rest_gyro_radps * params_.rest_gyro_radps;
  const bool still =
      !clipped && (gyro_radps - state_.rest_gyro_lp_radps).squaredNorm() < gyro_th2 &&
      state_.rest_gyro_lp_radps.squaredNorm() < gyro_th2 &&
      (accel_mps2 - state_.rest_accel_lp_mps2).squaredNorm() < params_.rest_accel_mps2 * params_.rest_accel_mps2;
  state_.rest_time_s = still ? state_.rest_time_s + dt_s : 0.0;
  if (state_.rest_time_s < params_.rest_min_s) return;

  Matrix6& P = state_.covariance;
  Matrix3 S = P.bottomRightCorner<3, 3>();
  S.diagonal().array() += params_.rest_bias_var_radps2_s / dt_s;
  const Eigen::Matrix<double, 6, 3> K = P.rightCols<3>() * S.inverse();
  const Eigen::Matrix<double, 6, 1> dx = K * (state_.rest_gyro_lp_radps - state_.gyro_bias_radps);
  state_.up += dx.head<3>();
  state_.gyro_bias_radps += dx.tail<3>();
  const Eigen::Matrix<double, 3, 6> HP = P.bottomRows<3>();
  P.noalias() -= K * HP;  // symmetrised in normalise()
}

Output DcmEkf::update(double t_s, const Vector3& gyro_radps, const Vector3& accel_mps2) {
  Output out;
  ++state_.samples;
  auto finish = [&](Status status) {
    out.status = status;
    out.up = state_.up;
    out.gyro_bias_radps = state_.gyro_bias_radps;
    out.at_rest = state_.rest_time_s >= params_.rest_min_s && params_.variant == Variant::kImproved;
    return out;
  };

  if (!std::isfinite(t_s) || !finite(gyro_radps) || !finite(accel_mps2)) {
    ++state_.rejected_non_finite;
    return finish(Status::kRejectedNonFinite);
  }
  const bool accel_saturated = accel_mps2.cwiseAbs().maxCoeff() >= params_.accel_saturation_mps2;
  if (!state_.initialised) {
    initialise(t_s, gyro_radps, accel_mps2, false);
    out.transient_accel_mps2 = accel_mps2 - params_.gravity_mps2 * state_.up;
    return finish(Status::kInitialised);
  }
  const double dt_s = t_s - state_.t_last_s;
  if (!(dt_s > 0.0)) {
    ++state_.rejected_time;
    return finish(Status::kRejectedTime);
  }
  if (dt_s > params_.max_gap_s) {
    ++state_.restarts;
    initialise(t_s, gyro_radps, accel_mps2, true);
    out.transient_accel_mps2 = accel_mps2 - params_.gravity_mps2 * state_.up;
    return finish(Status::kRestarted);
  }
  state_.t_last_s = t_s;

  const Vector3 omega_radps = gyro_radps - state_.gyro_bias_radps;
  // Rotation of the sensor over the step, exp([w dt x]) (Rodrigues); shared
  // by the prediction and the gyro-integrated frame of the improved variant.
  const Matrix3 step_rotation =
      params_.variant == Variant::kImproved ? rotation_from_vector(omega_radps * dt_s) : Matrix3::Identity();
  predict(dt_s, omega_radps, step_rotation);
  const bool gyro_saturated = gyro_radps.cwiseAbs().maxCoeff() >= params_.gyro_saturation_radps;
  if (gyro_saturated) ++state_.gyro_saturated;
  if (accel_saturated) {
    ++state_.accel_saturated;
    state_.rest_time_s = 0.0;
  }
  const Status status =
      accel_saturated ? Status::kAccelSaturated : (gyro_saturated ? Status::kGyroSaturated : Status::kOk);
  const double g = params_.gravity_mps2;

  if (params_.variant == Variant::kPaper) {
    if (gyro_saturated) {
      // The true rate is unknown beyond the clip: allow an error as large as
      // the step's whole rotation.
      const double angle_rad = omega_radps.norm() * dt_s;
      state_.covariance.topLeftCorner<3, 3>().diagonal().array() += angle_rad * angle_rad;
    }
    if (!accel_saturated) {
      // Variable measurement covariance (paper): R = r_acc + r_a * |a - g c3|,
      // per sample; our densities are divided by dt.
      const double a_len = (accel_mps2 - g * state_.up).norm();
      const double r = (params_.accel_var_mps2sq_s + params_.accel_var_gain_mps2_s * a_len) / dt_s;
      correct(accel_mps2, r);
      out.accel_used_mps2 = accel_mps2;
    }
    normalise();
    out.transient_accel_mps2 = accel_mps2 - g * state_.up;
    return finish(status);
  }

  // The accelerometer is low-passed in a frame that follows the gyroscope
  // (sensor -> that frame: R_lp_sensor, dR/dt = R [w x]): gravity is
  // constant there, so the low-pass removes transient accelerations without
  // delaying the gravity direction (the idea of VQF, Laidig & Seel 2023).
  // The frame and the low-pass advance on every sample, clipped or not.
  Matrix3& R = state_.R_lp_sensor;
  R = R * step_rotation;
  // Re-orthonormalise against rounding drift (about 1e-16 a step) every
  // 256 samples: one Gram-Schmidt.
  if ((state_.samples & 0xFFu) == 0) {
    const Vector3 x = R.col(0).normalized();
    const Vector3 y = (R.col(1) - x.dot(R.col(1)) * x).normalized();
    R.col(0) = x;
    R.col(1) = y;
    R.col(2) = x.cross(y);
  }

  // Improved variant. Saturation model: what finished clipped episodes hid
  // is estimated per axis and put back, with its uncertainty.
  ClipLosses lost;
  if (gyro_saturated || accel_saturated || state_.saturation.tracking) {
    lost = track_clips(state_.saturation,
                       SaturationParams{params_.accel_saturation_mps2, params_.gyro_saturation_radps,
                                        params_.clip_rel_sd},
                       t_s, dt_s, gyro_radps, accel_mps2, R);
    if (lost.rotation_cov_rad2.trace() > 0.0) apply_missed_rotation(lost.rotation_rad, lost.rotation_cov_rad2);
  }
  keep_previous_sample(state_.saturation, gyro_radps, accel_mps2, dt_s);

  const double tau_s = params_.accel_lowpass_tau_s;
  // No gating of large samples here: the low-pass removes a transient
  // because its integral (a velocity change) returns to zero; leaving out
  // its large part would leave the rest as a bias (it did on BROAD). A
  // clipped sample enters at the clip level (the true value is at least
  // that); the area the clip hid follows as an impulse once the episode is
  // over.
  const Vector3 a_lp = R * accel_mps2;
  if (tau_s > 0.0) {
    // x'' + 2 zeta w x' + w^2 x = w^2 u, semi-implicit Euler step (w dt << 1
    // at any rate worth running; steps up to max_gap_s stay stable).
    const double w = 1.4142135623730951 / tau_s;
    const double w2 = w * w;
    const double zeta = params_.accel_lowpass_damping;
    LowpassError& lp_error = state_.lp_error;
    if (lost.accel_area_var.sum() > 0.0) {
      // An input impulse of area A moves the derivative by w^2 A.
      state_.accel_lp_rate_mps3 += w2 * (R * lost.accel_area_mps);
      lp_error.rate_var += (w2 * w2) * (R * lost.accel_area_var.asDiagonal() * R.transpose());
      lp_error.active = true;
    }
    state_.accel_lp_rate_mps3 +=
        dt_s * (w2 * (a_lp - state_.accel_lp_mps2) - 2.0 * zeta * w * state_.accel_lp_rate_mps3);
    state_.accel_lp_mps2 += dt_s * state_.accel_lp_rate_mps3;
    // Once it is below a thousandth of the sample's own R, it no longer matters.
    if (lp_error.active)
      propagate_lowpass_error(lp_error, w, zeta, dt_s, tau_s, 1e-3 * params_.accel_var_mps2sq_s / dt_s);
  } else {
    state_.accel_lp_mps2 = a_lp;
  }
  const Vector3 z = R.transpose() * state_.accel_lp_mps2;

  // R grows with the transient left in the reading:
  // R = accel_var / dt * (1 + (|z - g c3| / transient_ref)^2), plus the
  // covariance of the low-pass error the clips left (sensor frame).
  const double ref2 = params_.transient_ref_mps2 * params_.transient_ref_mps2;
  const bool lp_error = state_.lp_error.active;
  Matrix3 lp_error_sensor;
  if (lp_error) lp_error_sensor = R.transpose() * state_.lp_error.var * R;
  const double tr2 = (z - g * state_.up).squaredNorm() / ref2;
  const double r = params_.accel_var_mps2sq_s / dt_s * (1.0 + tr2);
  if (params_.raw_accel_var_mps2sq_s > 0.0 && !accel_saturated) {
    // The raw sample as a second, weak measurement: unlike the low-passed
    // one it has no lag, so it tells the bias states how fast c3 drifts.
    // A clipped sample is left out: its transient is beyond (clip - g).
    const double tr_raw2 = (accel_mps2 - g * state_.up).squaredNorm() / ref2;
    const double r_raw = params_.raw_accel_var_mps2sq_s / dt_s * (1.0 + tr_raw2);
    if (!lp_error) {
      // Both have H = [I 0] and isotropic R, so the two sequential updates
      // equal one with the inverse-variance-weighted mean (saves an update).
      const Vector3 z_fused = (r_raw * z + r * accel_mps2) / (r + r_raw);
      correct(z_fused, r * r_raw / (r + r_raw));
    } else {
      correct(z, r, &lp_error_sensor);
      correct(accel_mps2, r_raw);
    }
  } else {
    correct(z, r, lp_error ? &lp_error_sensor : nullptr);
  }
  out.accel_used_mps2 = z;
  // A clipped sample enters the rest filters at its clip level, and is never still.
  update_rest(dt_s, gyro_radps, accel_mps2, accel_saturated || gyro_saturated);
  normalise();
  out.transient_accel_mps2 = accel_mps2 - g * state_.up;
  return finish(status);
}

// The rotation finished gyroscope clips hid, angle_rad (rotation vector,
// today's sensor frame), is applied to c3 and to the low-pass frame as the
// prediction would have. Its uncertainty angle_cov_rad2 moves c3 by
// c3 x dtheta, so it enters the c3 covariance as [c3 x] cov [c3 x]^T; the
// low-pass memory turned with the same wrong rotation, so its gravity is off
// by g times that (a covariance in the low-pass frame).
void DcmEkf::apply_missed_rotation(const Vector3& angle_rad, const Matrix3& angle_cov_rad2) {
  const Matrix3 M = rotation_from_vector(angle_rad);
  const Matrix3 A = M.transpose();
  state_.up = A * state_.up;
  state_.R_lp_sensor = state_.R_lp_sensor * M;
  // An error dtheta in the rotation moves c3 by c3 x dtheta.
  const Matrix3 C = skew(state_.up);
  const Matrix3 up_cov = C * angle_cov_rad2 * C.transpose();
  Matrix6& P = state_.covariance;
  const Matrix3 Pcb = A * P.topRightCorner<3, 3>();
  Matrix3 Pcc = A * P.topLeftCorner<3, 3>() * A.transpose();
  Pcc += up_cov;
  P.topLeftCorner<3, 3>() = Pcc;
  P.topRightCorner<3, 3>() = Pcb;
  P.bottomLeftCorner<3, 3>() = Pcb.transpose();
  if (params_.accel_lowpass_tau_s > 0.0) {
    const Matrix3& R = state_.R_lp_sensor;
    state_.lp_error.var += (params_.gravity_mps2 * params_.gravity_mps2) * (R * up_cov * R.transpose());
    state_.lp_error.active = true;
  }
}

}  // namespace boomsense::attitude
