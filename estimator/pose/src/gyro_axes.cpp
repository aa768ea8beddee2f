#include "boomsense/pose/gyro_axes.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace boomsense::pose {

void GyroAxisFit::add(const Eigen::Vector3d& gyro_integral_rad, double joint_turn_rad, double slew_turn_rad,
                      double joint_angle_rad, double window_s) {
  if (!gyro_integral_rad.allFinite() || !std::isfinite(joint_turn_rad) || !std::isfinite(slew_turn_rad) ||
      !std::isfinite(joint_angle_rad) || !(window_s > 0))
    return;
  const double dj = rides_joint_ ? joint_turn_rad : 0.0;
  const double theta = rides_joint_ ? joint_angle_rad : 0.0;
  const Eigen::Vector4d x(dj, slew_turn_rad * std::cos(theta), slew_turn_rad * std::sin(theta), window_s);
  ata_ += x * x.transpose();
  atb_ += x * gyro_integral_rad.transpose();
  btb_ += gyro_integral_rad.cwiseProduct(gyro_integral_rad);
  joint_travel_ += std::abs(dj);
  slew_travel_ += std::abs(slew_turn_rad);
  slew_direction_sum_ += std::abs(slew_turn_rad) * Eigen::Vector2d(std::cos(theta), std::sin(theta));
  window_s_ += window_s;
  ++n_;
  if (rides_joint_ && std::abs(slew_turn_rad) < slew_free_rad_) {
    const Eigen::Vector2d xs(dj, window_s);
    still_ata_ += xs * xs.transpose();
    still_atb_ += xs * gyro_integral_rad.transpose();
    still_joint_travel_ += std::abs(dj);
    ++still_n_;
  }
}

std::optional<UnitGyroCalibration> GyroAxisFit::fit(const Params& params, std::string& why_not) const {
  const bool joint_ok = rides_joint_ && joint_travel_ >= params.min_travel_rad;
  const bool slew_ok = slew_travel_ >= params.min_travel_rad;
  if (!joint_ok && !slew_ok) {
    why_not = "the drive turned it by " + std::to_string(joint_travel_ * 57.29578) + " deg about its joint and " +
              std::to_string(slew_travel_ * 57.29578) + " deg in slew; " +
              std::to_string(params.min_travel_rad * 57.29578) + " deg are needed";
    return std::nullopt;
  }
  // theta0, the slew-weighted mean angle: the slew regressors turned by it
  // (cos(theta - theta0) = cos theta cos theta0 + sin theta sin theta0, and so on).
  const double theta0 =
      slew_direction_sum_.norm() > 0 ? std::atan2(slew_direction_sum_.y(), slew_direction_sum_.x()) : 0.0;
  Matrix4d m = Matrix4d::Identity();
  m.block<2, 2>(1, 1) << std::cos(theta0), std::sin(theta0), -std::sin(theta0), std::cos(theta0);
  const Matrix4d ata = m * ata_ * m.transpose();
  const Matrix43d atb = m * atb_;
  const bool side_ok = slew_ok && ata(2, 2) >= params.min_side_spread_rad * params.min_side_spread_rad * ata(1, 1);
  // Least squares on the regressors that moved; the others are dropped (a
  // column of zeros would make the normal matrix singular).
  Matrix4d a = ata;
  Matrix43d b = atb;
  const auto drop = [&](int i) {
    a.row(i).setZero();
    a.col(i).setZero();
    a(i, i) = 1.0;
    b.row(i).setZero();
  };
  if (!joint_ok) drop(0);
  if (!slew_ok) drop(1);
  if (!side_ok) drop(2);
  const Eigen::LDLT<Matrix4d> normal(a);
  const Matrix43d u = normal.solve(b);  // rows: u_joint, u_slew, u_side, bias
  UnitGyroCalibration cal;
  cal.samples = n_;
  cal.joint_travel_rad = joint_travel_;
  cal.slew_travel_rad = slew_travel_;
  const Eigen::Vector3d u_joint = u.row(0).transpose(), u_slew = u.row(1).transpose();
  // Residual: E|w - U^T x|^2 = sum(b^2) - 2 tr(U^T A^T B) + tr(U^T A U), per sample and axis.
  const double sse = btb_.sum() - 2.0 * (u.transpose() * atb).trace() + (u.transpose() * ata * u).trace();
  // As a rate: the windows' RMS residual turn over their mean length.
  const double mean_window_s = window_s_ / static_cast<double>(std::max<size_t>(n_, 1));
  cal.residual_radps = std::sqrt(std::max(0.0, sse) / (3.0 * static_cast<double>(std::max<size_t>(n_, 1)))) /
                       std::max(mean_window_s, 1e-9);
  const auto gain_ok = [&](double g) { return g >= params.min_gain && g <= params.max_gain; };
  if (joint_ok && !gain_ok(u_joint.norm())) {
    why_not = "its gain about the joint came out " + std::to_string(u_joint.norm()) + ", outside " +
              std::to_string(params.min_gain) + ".." + std::to_string(params.max_gain) +
              " (the gyro or the ECU's joint reading is not what the model assumes)";
    return std::nullopt;
  }
  if (slew_ok && !gain_ok(u_slew.norm())) {
    why_not = "its gain about the slew came out " + std::to_string(u_slew.norm()) + ", outside " +
              std::to_string(params.min_gain) + ".." + std::to_string(params.max_gain);
    return std::nullopt;
  }
  if (joint_ok && slew_ok) {
    const double skew_deg = std::abs(
        90.0 - std::acos(std::clamp(u_joint.normalized().dot(u_slew.normalized()), -1.0, 1.0)) * 57.29577951308232);
    if (skew_deg > params.max_axis_skew_deg) {
      why_not = "its joint and slew axes came out " + std::to_string(90.0 - skew_deg) + " deg apart, not ~90";
      return std::nullopt;
    }
  }
  cal.slew_free_windows = still_n_;
  if (joint_ok && still_joint_travel_ >= params.min_travel_rad) {
    const Eigen::Vector3d still_axis = still_ata_.ldlt().solve(still_atb_).row(0).transpose().normalized();
    cal.slew_free_axis_deg =
        std::acos(std::clamp(std::abs(still_axis.dot(u_joint.normalized())), 0.0, 1.0)) * 57.29577951308232;
  }
  if (joint_ok && slew_ok) {
    const Eigen::Vector3d ja = u_joint.normalized();
    const Eigen::Vector3d z = (u_slew - u_slew.dot(ja) * ja).normalized();
    const Eigen::Vector3d n = ja.cross(z);
    // The third direction: what the gyro read about a x z while the slew
    // turned the vertical towards it (-u_side), when the drive pitched the
    // unit far enough to set that gain to within max_side_sigma; else as it is.
    Eigen::Vector3d third = n;
    if (side_ok && n_ > 4) {
      const double var = std::max(0.0, sse) / (3.0 * static_cast<double>(n_ - 4));
      const double sigma = std::sqrt(var * normal.solve(Matrix4d::Identity())(2, 2));
      const Eigen::Vector3d side = -u.row(2).transpose();
      if (sigma <= params.max_side_sigma && gain_ok(side.norm()) &&
          std::acos(std::clamp(side.normalized().dot(n), -1.0, 1.0)) * 57.29577951308232 <= params.max_axis_skew_deg)
        third = side;
    }
    Eigen::Matrix3d measured, target;
    measured << u_joint, u_slew, third;
    target << ja, z, n;
    cal.correction = target * measured.inverse();
    cal.joint_axis = ja;
    cal.slew_axis = z;
    cal.joint_gain = u_joint.norm();
    cal.slew_gain = u_slew.norm();
  } else if (joint_ok) {
    const Eigen::Vector3d ja = u_joint.normalized();
    cal.correction = Eigen::Matrix3d::Identity() + (1.0 / u_joint.norm() - 1.0) * ja * ja.transpose();
    cal.joint_axis = ja;
    cal.joint_gain = u_joint.norm();
  } else {
    const Eigen::Vector3d z = u_slew.normalized();
    cal.correction = Eigen::Matrix3d::Identity() + (1.0 / u_slew.norm() - 1.0) * z * z.transpose();
    cal.slew_axis = z;
    cal.slew_gain = u_slew.norm();
  }
  return cal;
}

}  // namespace boomsense::pose
