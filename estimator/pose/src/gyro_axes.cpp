#include "boomsense/pose/gyro_axes.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace boomsense::pose {

void GyroAxisFit::add(const Eigen::Vector3d& gyro_radps, double joint_rate_radps, double slew_rate_radps, double dt_s) {
  if (!gyro_radps.allFinite() || !std::isfinite(joint_rate_radps) || !std::isfinite(slew_rate_radps)) return;
  const double rj = rides_joint_ ? joint_rate_radps : 0.0;
  const Eigen::Vector3d x(rj, slew_rate_radps, 1.0);
  ata_ += x * x.transpose();
  atb_ += x * gyro_radps.transpose();
  btb_ += gyro_radps.cwiseProduct(gyro_radps);
  if (dt_s > 0 && dt_s < 0.5) {
    joint_travel_ += std::abs(rj) * dt_s;
    slew_travel_ += std::abs(slew_rate_radps) * dt_s;
  }
  ++n_;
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
  // Least squares on the regressors that moved; the others are dropped (a
  // column of zeros would make the normal matrix singular).
  Eigen::Matrix3d a = ata_;
  Eigen::Matrix3d b = atb_;
  if (!joint_ok) {
    a.row(0).setZero();
    a.col(0).setZero();
    a(0, 0) = 1.0;
    b.row(0).setZero();
  }
  if (!slew_ok) {
    a.row(1).setZero();
    a.col(1).setZero();
    a(1, 1) = 1.0;
    b.row(1).setZero();
  }
  const Eigen::Matrix3d u = a.ldlt().solve(b);  // rows: u_joint, u_slew, bias
  UnitGyroCalibration cal;
  cal.samples = n_;
  cal.joint_travel_rad = joint_travel_;
  cal.slew_travel_rad = slew_travel_;
  const Eigen::Vector3d u_joint = u.row(0).transpose(), u_slew = u.row(1).transpose();
  // Residual: E|w - U^T x|^2 = sum(b^2) - 2 tr(U^T A^T B) + tr(U^T A U), per sample and axis.
  const double sse = btb_.sum() - 2.0 * (u.transpose() * atb_).trace() + (u.transpose() * ata_ * u).trace();
  cal.residual_radps = std::sqrt(std::max(0.0, sse) / (3.0 * static_cast<double>(std::max<size_t>(n_, 1))));
  if (joint_ok && slew_ok) {
    const Eigen::Vector3d ja = u_joint.normalized();
    const Eigen::Vector3d z = (u_slew - u_slew.dot(ja) * ja).normalized();
    const Eigen::Vector3d n = ja.cross(z);
    Eigen::Matrix3d measured, target;
    measured << u_joint, u_slew, n;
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
