// Compares the calibration files `boomsense calib imu` wrote with the truth
// of a `boomsense sim --programme calibration` session (its units.json).
//
//   bench_calibration_sim_truth UNITS.json CALIB_DIR
//
// The simulator's model (units.json "bias_model", docs/simulator.md) is
// s = diag(1 + tempco dT) M a + n FS (a/FS)^3 + b(T) with a full 3x3 M, a
// per-axis gain temperature coefficient and a cubic b(T) (older files: no
// tempco, quadratic b, read as zero). Only |a| is observable from still
// poses, so the comparable gain at T is the diagonal of the upper-triangular
// R of M(T)^-1 = Q R (QR, R_ii > 0): g_i = 1 / R_ii, and the cross-axis terms
// are C = R diag(g) (at T_ref). The cubic nonlinearity is not compared: at
// |a| = 1 g and +-8 g full scale it is n/64 of a gain, below 0.01 %.
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration_files/imu_calibration_file.hpp"

namespace cal = boomsense::calibration;
namespace cf = boomsense::calibration_files;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s UNITS.json CALIB_DIR\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "%s: cannot open\n", argv[1]);
    return 1;
  }
  const auto j = nlohmann::json::parse(in);
  double worst_b = 0, worst_g = 0, worst_w = 0, worst_c = 0;
  std::printf("%-8s %-18s %11s %12s %9s %12s %11s\n", "serial", "method", "range degC", "bias m/s^2", "gain %",
              "gyro deg/s", "cross mrad");
  for (const auto& u : j.at("units")) {
    const auto serial = u.at("serial").get<uint32_t>();
    const auto path = cf::calibration_file_name(argv[2], serial);
    const cal::ImuCalibration c = cf::read_calibration(path);
    Eigen::Matrix3d M;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k)
        M(r, k) = u.at("accel_gain").at(static_cast<size_t>(r)).at(static_cast<size_t>(k)).get<double>();
    const auto value_or_zero = [&](const char* key, size_t a) {
      return u.contains(key) ? u.at(key).at(a).get<double>() : 0.0;
    };
    // g_i and C of M(dT) (see the header).
    const auto comparable = [&](double d, Eigen::Vector3d& g, Eigen::Matrix3d& C) {
      Eigen::Matrix3d Mt = M;
      for (size_t a = 0; a < 3; ++a)
        Mt.row(static_cast<Eigen::Index>(a)) *= 1.0 + value_or_zero("accel_gain_tempco_per_degC", a) * d;
      Eigen::HouseholderQR<Eigen::Matrix3d> qr(Mt.inverse());
      Eigen::Matrix3d R = qr.matrixQR().triangularView<Eigen::Upper>();
      for (int r = 0; r < 3; ++r)
        if (R(r, r) < 0) R.row(r) *= -1.0;  // Q absorbs the sign
      g = Eigen::Vector3d(1.0 / R(0, 0), 1.0 / R(1, 1), 1.0 / R(2, 2));
      C = R * g.asDiagonal();
    };
    Eigen::Vector3d g;
    Eigen::Matrix3d C;
    comparable(0.0, g, C);
    const double cross_err = std::max({std::abs(C(0, 1) - c.accel_cross[0]), std::abs(C(0, 2) - c.accel_cross[1]),
                                       std::abs(C(1, 2) - c.accel_cross[2])});
    const double tref = u.at("reference_temp_degC").get<double>();
    double eb = 0, eg = 0, ew = 0;
    for (double t = c.min_degC; t <= c.max_degC + 1e-9; t += 0.25) {
      const auto k = c.at(t);
      const double d = t - tref;
      comparable(d, g, C);
      for (size_t a = 0; a < 3; ++a) {
        const auto& ab = u.at("accel_bias_coef_mps2").at(a);
        const auto& gb = u.at("gyro_bias_coef_radps").at(a);
        const double b = ab.at(0).get<double>() + ab.at(1).get<double>() * d + ab.at(2).get<double>() * d * d +
                         value_or_zero("accel_bias_cubic_mps2_per_degC3", a) * d * d * d;
        const double w = gb.at(0).get<double>() + gb.at(1).get<double>() * d + gb.at(2).get<double>() * d * d +
                         value_or_zero("gyro_bias_cubic_radps_per_degC3", a) * d * d * d;
        eb = std::max(eb, std::abs(k.accel_bias_mps2[a] - b));
        eg = std::max(eg, std::abs(k.accel_gain[a] / g(static_cast<Eigen::Index>(a)) - 1.0));
        ew = std::max(ew, std::abs(k.gyro_bias_radps[a] - w));
      }
    }
    std::printf("%-8u %-18s %5.1f..%4.1f %12.4f %9.4f %12.4f %11.2f\n", serial, c.method.c_str(), c.min_degC,
                c.max_degC, eb, eg * 100.0, ew * 180.0 / 3.14159265358979323846, cross_err * 1e3);
    worst_b = std::max(worst_b, eb);
    worst_g = std::max(worst_g, eg);
    worst_w = std::max(worst_w, ew);
    worst_c = std::max(worst_c, cross_err);
  }
  std::printf(
      "worst: bias %.4f m/s^2, gain %.4f %%, gyro bias %.4f deg/s, cross-axis %.2f mrad (cross-axis only if fitted)\n",
      worst_b, worst_g * 100.0, worst_w * 180.0 / 3.14159265358979323846, worst_c * 1e3);
  return 0;
}
