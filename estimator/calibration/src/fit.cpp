#include "boomsense/calibration/fit.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

namespace boomsense::calibration {
namespace {

constexpr double kPi = 3.14159265358979323846;

double norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// Won and Golnaraghi (design document eq 3): a still accelerometer measures
// s_i = a_i g_i + b_i with |a| = g_earth, so per pose
//   r = sqrt(sum_i ((c_i - b_i) / g_i)^2) - g_earth.
struct StillPoseResidual {
  StillPoseResidual(const Vec3& c, double gravity) : c_(c), gravity_(gravity) {}
  template <typename T>
  bool operator()(const T* b, const T* g, T* r) const {
    T sum = T(0);
    for (int i = 0; i < 3; ++i) {
      const T u = (T(c_[static_cast<size_t>(i)]) - b[i]) / g[i];
      sum += u * u;
    }
    r[0] = ceres::sqrt(sum) - T(gravity_);
    return true;
  }
  Vec3 c_;
  double gravity_;
};

// Joint model, one point at temperature T between knots k and k+1 (weight w
// on k+1): b = (1-w) b_k + w b_k+1, g likewise, u = (c - b) / g (eq 2),
// a = C u with C upper triangular (cross-axis terms), r = (|a| - g_earth) / sigma.
struct JointAccelResidual {
  JointAccelResidual(const Vec3& c, double w, double gravity, double sigma)
      : c_(c), w_(w), gravity_(gravity), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* b0, const T* b1, const T* g0, const T* g1, const T* cross, T* r) const {
    T u[3];
    for (int i = 0; i < 3; ++i) {
      const T b = T(1.0 - w_) * b0[i] + T(w_) * b1[i];
      const T g = T(1.0 - w_) * g0[i] + T(w_) * g1[i];
      u[i] = (T(c_[static_cast<size_t>(i)]) - b) / g;
    }
    const T ax = u[0] + cross[0] * u[1] + cross[1] * u[2];
    const T ay = u[1] + cross[2] * u[2];
    const T az = u[2];
    r[0] = (ceres::sqrt(ax * ax + ay * ay + az * az) - T(gravity_)) / T(sigma_);
    return true;
  }
  Vec3 c_;
  double w_, gravity_, sigma_;
};

// Gyro at rest reads its bias: r = (c - b_gyro(T)) / sigma.
struct JointGyroResidual {
  JointGyroResidual(const Vec3& c, double w, double sigma) : c_(c), w_(w), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* b0, const T* b1, T* r) const {
    for (int i = 0; i < 3; ++i)
      r[i] = (T(c_[static_cast<size_t>(i)]) - (T(1.0 - w_) * b0[i] + T(w_) * b1[i])) / T(sigma_);
    return true;
  }
  Vec3 c_;
  double w_, sigma_;
};

// Smoothness prior: second difference over three neighbouring knots.
struct SecondDifference {
  explicit SecondDifference(double sigma) : sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* p0, const T* p1, const T* p2, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (p0[i] - T(2.0) * p1[i] + p2[i]) / T(sigma_);
    return true;
  }
  double sigma_;
};

struct ZeroPrior {
  explicit ZeroPrior(double sigma) : sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* p, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = p[i] / T(sigma_);
    return true;
  }
  double sigma_;
};

ceres::Solver::Options solver_options(ceres::LinearSolverType type) {
  ceres::Solver::Options o;
  o.linear_solver_type = type;
  if (type == ceres::SPARSE_NORMAL_CHOLESKY) {
    // The joint problem is banded (each point touches two neighbouring knots).
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE))
      o.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE))
      o.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    else
      o.linear_solver_type = ceres::DENSE_QR;
  }
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  o.max_num_iterations = 200;
  o.function_tolerance = 1e-10;
  o.parameter_tolerance = 1e-9;
  o.gradient_tolerance = 1e-12;
  o.num_threads = 1;
  return o;
}

long grid_index(double temp_degC, double step) { return std::lround(temp_degC / step); }

// Points of all poses at each grid temperature, within [lo, hi].
std::map<long, std::vector<const PosePoint*>> points_by_temperature(std::span<const PoseData> poses, double step,
                                                                    double lo, double hi) {
  std::map<long, std::vector<const PosePoint*>> out;
  for (const auto& pose : poses)
    for (const auto& p : pose.points)
      if (p.temp_degC >= lo - 1e-9 && p.temp_degC <= hi + 1e-9) out[grid_index(p.temp_degC, step)].push_back(&p);
  return out;
}

// What every fit's result states before its terms: whose, how fitted, over
// which temperatures, against which gravity.
ImuCalibration calibration_header(uint32_t serial, const char* method, double lo, double hi, const FitParams& params) {
  ImuCalibration cal;
  cal.serial = serial;
  cal.method = method;
  cal.min_degC = lo;
  cal.max_degC = hi;
  cal.gravity_mps2 = params.gravity_mps2;
  return cal;
}

ImuCalibration fit_per_temperature(uint32_t serial, std::span<const PoseData> poses, bool robust, double lo, double hi,
                                   const FitParams& params, double point_step) {
  ImuCalibration cal =
      calibration_header(serial, robust ? "per-temperature-robust" : "design-document", lo, hi, params);
  const auto by_t = points_by_temperature(poses, point_step, lo, hi);
  for (const auto& [idx, pts] : by_t) {
    const double t = static_cast<double>(idx) * point_step;
    // Design document: calibration points at each even degree.
    if (std::lround(t) % 2 != 0 || std::abs(t - std::round(t)) > 1e-9) continue;
    if (pts.size() < params.min_poses) continue;
    CalibrationKnot k;
    k.temp_degC = t;
    double b[3] = {0, 0, 0}, g[3] = {1, 1, 1};
    // One loss shared by the poses (the problem must not own it twice).
    ceres::Problem::Options popt;
    popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    ceres::LossFunctionWrapper loss(nullptr, ceres::TAKE_OWNERSHIP);
    for (const PosePoint* p : pts) {
      auto* cost = new ceres::AutoDiffCostFunction<StillPoseResidual, 1, 3, 3>(
          new StillPoseResidual(p->accel_mps2, params.gravity_mps2));
      problem.AddResidualBlock(cost, &loss, b, g);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options(ceres::DENSE_QR), &problem, &summary);
    if (robust) {
      // Robust second pass from the least-squares solution: started at
      // b = 0, g = 1 the Cauchy loss would already discount every pose.
      loss.Reset(new ceres::CauchyLoss(params.robust_scale_mps2), ceres::TAKE_OWNERSHIP);
      ceres::Solve(solver_options(ceres::DENSE_QR), &problem, &summary);
    }
    for (size_t i = 0; i < 3; ++i) {
      k.accel_bias_mps2[i] = b[i];
      k.accel_gain[i] = g[i];
      // Design document eq 4: trimmed mean, the largest and smallest dropped.
      double sum = 0.0, mx = -1e300, mn = 1e300;
      for (const PosePoint* p : pts) {
        sum += p->gyro_radps[i];
        mx = std::max(mx, p->gyro_radps[i]);
        mn = std::min(mn, p->gyro_radps[i]);
      }
      k.gyro_bias_radps[i] = (sum - mx - mn) / static_cast<double>(pts.size() - 2);
    }
    cal.knots.push_back(k);
  }
  if (cal.knots.empty())
    throw std::runtime_error("serial " + std::to_string(serial) + ": no even degree in [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "] degC is covered by " + std::to_string(params.min_poses) +
                             " poses");
  return cal;
}

ImuCalibration fit_joint(uint32_t serial, std::span<const PoseData> poses, bool cross_axis, double lo, double hi,
                         const FitParams& params, const ImuCalibration* start) {
  ImuCalibration cal = calibration_header(serial, cross_axis ? "joint-cross-axis" : "joint", lo, hi, params);
  const double step = params.knot_step_degC;
  const double t0 = std::floor(lo / step) * step;
  const auto nk = static_cast<size_t>(std::max(2.0, std::ceil((hi - t0) / step - 1e-9) + 1.0));
  std::vector<std::array<double, 3>> b(nk, {0, 0, 0}), g(nk, {1, 1, 1}), bg(nk, {0, 0, 0});
  std::array<double, 3> cross = {0, 0, 0};
  if (start != nullptr) {
    for (size_t k = 0; k < nk; ++k) {
      const auto init = start->at(t0 + static_cast<double>(k) * step);
      b[k] = init.accel_bias_mps2;
      g[k] = init.accel_gain;
      bg[k] = init.gyro_bias_radps;
    }
    if (cross_axis) cross = start->accel_cross;
  }

  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  // Shared losses, trivial for the first pass (see fit_per_temperature).
  ceres::LossFunctionWrapper accel_loss(nullptr, ceres::TAKE_OWNERSHIP);
  ceres::LossFunctionWrapper gyro_loss(nullptr, ceres::TAKE_OWNERSHIP);
  size_t npoints = 0;
  for (const auto& pose : poses) {
    for (const auto& p : pose.points) {
      if (p.temp_degC < lo - 1e-9 || p.temp_degC > hi + 1e-9) continue;
      const double x = (p.temp_degC - t0) / step;
      const size_t k = std::min(static_cast<size_t>(std::max(0.0, std::floor(x))), nk - 2);
      const double w = x - static_cast<double>(k);
      auto* acost = new ceres::AutoDiffCostFunction<JointAccelResidual, 1, 3, 3, 3, 3, 3>(
          new JointAccelResidual(p.accel_mps2, w, params.gravity_mps2, params.point_sigma_mps2));
      problem.AddResidualBlock(acost, &accel_loss, b[k].data(), b[k + 1].data(), g[k].data(), g[k + 1].data(),
                               cross.data());
      auto* gcost = new ceres::AutoDiffCostFunction<JointGyroResidual, 3, 3, 3>(
          new JointGyroResidual(p.gyro_radps, w, params.gyro_point_sigma_radps));
      problem.AddResidualBlock(gcost, &gyro_loss, bg[k].data(), bg[k + 1].data());
      ++npoints;
    }
  }
  if (npoints == 0)
    throw std::runtime_error("serial " + std::to_string(serial) + ": no regression points in the calibrated range");
  for (size_t k = 0; k + 2 < nk; ++k) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<SecondDifference, 3, 3, 3, 3>(new SecondDifference(params.bias_curvature_mps2)),
        nullptr, b[k].data(), b[k + 1].data(), b[k + 2].data());
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<SecondDifference, 3, 3, 3, 3>(new SecondDifference(params.gain_curvature)),
        nullptr, g[k].data(), g[k + 1].data(), g[k + 2].data());
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SecondDifference, 3, 3, 3, 3>(
                                 new SecondDifference(params.gyro_curvature_radps)),
                             nullptr, bg[k].data(), bg[k + 1].data(), bg[k + 2].data());
  }
  // Knots beyond the data are held by the prior alone; a block no residual
  // uses must not be left free (Ceres would report it rank-deficient).
  for (size_t k = 0; k < nk; ++k) {
    if (!problem.HasParameterBlock(b[k].data())) {
      problem.AddParameterBlock(b[k].data(), 3);
      problem.AddParameterBlock(g[k].data(), 3);
    }
    if (!problem.HasParameterBlock(bg[k].data())) problem.AddParameterBlock(bg[k].data(), 3);
  }
  if (cross_axis) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ZeroPrior, 3, 3>(new ZeroPrior(params.cross_prior)),
                             nullptr, cross.data());
  } else {
    problem.SetParameterBlockConstant(cross.data());
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(ceres::SPARSE_NORMAL_CHOLESKY), &problem, &summary);
  accel_loss.Reset(new ceres::CauchyLoss(params.robust_scale_mps2 / params.point_sigma_mps2), ceres::TAKE_OWNERSHIP);
  gyro_loss.Reset(new ceres::CauchyLoss(params.gyro_robust_scale_radps / params.gyro_point_sigma_radps),
                  ceres::TAKE_OWNERSHIP);
  ceres::Solve(solver_options(ceres::SPARSE_NORMAL_CHOLESKY), &problem, &summary);
  if (!summary.IsSolutionUsable())
    throw std::runtime_error("serial " + std::to_string(serial) + ": joint fit failed: " + summary.message);

  for (size_t k = 0; k < nk; ++k) {
    CalibrationKnot knot;
    knot.temp_degC = t0 + static_cast<double>(k) * step;
    knot.accel_bias_mps2 = b[k];
    knot.accel_gain = g[k];
    knot.gyro_bias_radps = bg[k];
    cal.knots.push_back(knot);
  }
  cal.accel_cross = cross;
  return cal;
}

}  // namespace

const char* to_string(FitMethod method) {
  switch (method) {
    case FitMethod::kDesignDocument: return "design-document";
    case FitMethod::kPerTemperatureRobust: return "per-temperature-robust";
    case FitMethod::kJoint: return "joint";
    case FitMethod::kJointCrossAxis: return "joint-cross-axis";
  }
  return "?";
}

std::vector<PosePoint> regression_points(const UnitSeries& s, const ReduceParams& params) {
  std::vector<size_t> order;
  order.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i)
    if (!std::isnan(s.temp_smooth_degC[i])) order.push_back(i);
  std::vector<PosePoint> out;
  if (order.empty()) return out;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return s.temp_smooth_degC[a] < s.temp_smooth_degC[b]; });
  std::vector<double> temps(order.size());
  for (size_t i = 0; i < order.size(); ++i) temps[i] = s.temp_smooth_degC[order[i]];
  // Design document 4.1: bounds with a half-degree margin on either side.
  const double lo = temps.front() + params.margin_degC;
  const double hi = temps.back() - params.margin_degC;
  const double half = 0.5 * params.window_degC;
  for (double kk = std::ceil(lo / params.step_degC - 1e-9); kk * params.step_degC <= hi + 1e-9; kk += 1.0) {
    const double t = kk * params.step_degC;
    const auto first = std::lower_bound(temps.begin(), temps.end(), t - half);
    const auto last = std::upper_bound(temps.begin(), temps.end(), t + half);
    const auto n = static_cast<size_t>(last - first);
    if (n < params.min_samples) continue;
    // Regression line y = c + m (T - t) per axis over the window; c is the
    // value at the calibration point. x = T - t keeps the sums well scaled.
    double sx = 0, sxx = 0, sy[6] = {}, sxy[6] = {};
    for (auto it = first; it != last; ++it) {
      const size_t i = order[static_cast<size_t>(it - temps.begin())];
      const double x = *it - t;
      sx += x;
      sxx += x * x;
      for (size_t a = 0; a < 3; ++a) {
        sy[a] += s.accel_mps2[i][a];
        sxy[a] += x * s.accel_mps2[i][a];
        sy[3 + a] += s.gyro_radps[i][a];
        sxy[3 + a] += x * s.gyro_radps[i][a];
      }
    }
    const double dn = static_cast<double>(n);
    const double mx = sx / dn;
    const double vxx = sxx - dn * mx * mx;
    PosePoint p;
    p.temp_degC = t;
    p.samples = n;
    for (size_t c = 0; c < 6; ++c) {
      const double my = sy[c] / dn;
      // A plateau (all samples at one temperature) has no slope: the mean.
      const double slope = vxx > 1e-12 * dn ? (sxy[c] - dn * mx * my) / vxx : 0.0;
      const double value = my - slope * mx;
      (c < 3 ? p.accel_mps2[c] : p.gyro_radps[c - 3]) = value;
    }
    out.push_back(p);
  }
  return out;
}

PoseData reduce_pose(const UnitSeries& s, const std::string& file, const ReduceParams& params) {
  PoseData pose;
  pose.file = file;
  pose.serial = s.serial;
  pose.samples = s.size();
  pose.min_degC = 1e300;
  pose.max_degC = -1e300;
  Vec3 sum{};
  for (size_t i = 0; i < s.size(); ++i) {
    for (size_t a = 0; a < 3; ++a) sum[a] += s.accel_mps2[i][a];
    if (!std::isnan(s.temp_smooth_degC[i])) {
      pose.min_degC = std::min(pose.min_degC, s.temp_smooth_degC[i]);
      pose.max_degC = std::max(pose.max_degC, s.temp_smooth_degC[i]);
    }
  }
  if (pose.min_degC > pose.max_degC) pose.min_degC = pose.max_degC = std::numeric_limits<double>::quiet_NaN();
  const double n = norm(sum);
  if (n > 0) pose.gravity_dir = {sum[0] / n, sum[1] / n, sum[2] / n};

  // Movement: mean direction of 1 s chunks, compared 2 chunks apart. Bias
  // drift with temperature turns the vector far more slowly than a hand does.
  std::vector<Vec3> chunk_mean;
  std::vector<double> chunk_t;
  Vec3 acc{};
  size_t cnt = 0;
  double chunk_start = s.size() > 0 ? s.t_s[0] : 0.0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.t_s[i] - chunk_start >= params.chunk_s && cnt > 0) {
      chunk_mean.push_back(
          {acc[0] / static_cast<double>(cnt), acc[1] / static_cast<double>(cnt), acc[2] / static_cast<double>(cnt)});
      chunk_t.push_back(chunk_start);
      acc = {};
      cnt = 0;
      chunk_start = s.t_s[i];
    }
    for (size_t a = 0; a < 3; ++a) acc[a] += s.accel_mps2[i][a];
    ++cnt;
  }
  for (size_t c = 2; c < chunk_mean.size(); ++c) {
    const Vec3& u = chunk_mean[c];
    const Vec3& v = chunk_mean[c - 2];
    const double d = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (norm(u) * norm(v));
    const double ang = std::acos(std::clamp(d, -1.0, 1.0)) * 180.0 / kPi;
    if (ang > pose.max_move_deg) {
      pose.max_move_deg = ang;
      pose.move_t_s = chunk_t[c];
    }
  }
  pose.points = regression_points(s, params);
  return pose;
}

ImuCalibration fit_calibration(uint32_t serial, std::span<const PoseData> poses, FitMethod method, double min_degC,
                               double max_degC, const FitParams& params, const ImuCalibration* start) {
  const ReduceParams rp;
  switch (method) {
    case FitMethod::kDesignDocument:
      return fit_per_temperature(serial, poses, false, min_degC, max_degC, params, rp.step_degC);
    case FitMethod::kPerTemperatureRobust:
      return fit_per_temperature(serial, poses, true, min_degC, max_degC, params, rp.step_degC);
    case FitMethod::kJoint: return fit_joint(serial, poses, false, min_degC, max_degC, params, start);
    case FitMethod::kJointCrossAxis: return fit_joint(serial, poses, true, min_degC, max_degC, params, start);
  }
  throw std::logic_error("unknown fit method");
}

PoseResidual pose_residual(const ImuCalibration& cal, const PoseData& pose, double gravity_mps2) {
  PoseResidual r;
  double sa = 0.0, sg = 0.0;
  for (const auto& p : pose.points) {
    if (p.temp_degC < cal.min_degC - 1e-9 || p.temp_degC > cal.max_degC + 1e-9) continue;
    const Vec3 a = cal.accel_mps2(p.accel_mps2, p.temp_degC);
    const Vec3 w = cal.gyro_radps(p.gyro_radps, p.temp_degC);
    const double e = norm(a) - gravity_mps2;
    sa += e * e;
    sg += w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    ++r.points;
  }
  if (r.points > 0) {
    r.accel_rms_mps2 = std::sqrt(sa / static_cast<double>(r.points));
    r.gyro_rms_radps = std::sqrt(sg / static_cast<double>(r.points));
  }
  return r;
}

MethodScore heldout_score(uint32_t serial, std::span<const PoseData> poses, FitMethod method, double min_degC,
                          double max_degC, const FitParams& params, const ImuCalibration* start) {
  MethodScore score;
  score.method = to_string(method);
  double sa = 0.0, sg = 0.0;
  size_t points = 0;
  std::vector<PoseData> rest;
  std::vector<Vec3> cross;
  for (size_t out = 0; out < poses.size(); ++out) {
    rest.clear();
    for (size_t i = 0; i < poses.size(); ++i)
      if (i != out) rest.push_back(poses[i]);
    ImuCalibration cal;
    try {
      cal = fit_calibration(serial, rest, method, min_degC, max_degC, params, start);
    } catch (const std::runtime_error&) {
      continue;  // this fold leaves too few poses somewhere: not scored
    }
    const PoseResidual r = pose_residual(cal, poses[out], params.gravity_mps2);
    sa += r.accel_rms_mps2 * r.accel_rms_mps2 * static_cast<double>(r.points);
    sg += r.gyro_rms_radps * r.gyro_rms_radps * static_cast<double>(r.points);
    points += r.points;
    ++score.folds;
    cross.push_back(cal.accel_cross);
  }
  if (method == FitMethod::kJointCrossAxis && cross.size() >= 2) {
    // Jackknife: sqrt((n-1)/n sum (c_i - mean)^2).
    const auto n = static_cast<double>(cross.size());
    for (size_t a = 0; a < 3; ++a) {
      double mean = 0.0, ss = 0.0;
      for (const auto& c : cross) mean += c[a] / n;
      for (const auto& c : cross) ss += (c[a] - mean) * (c[a] - mean);
      score.cross_sigma[a] = std::sqrt((n - 1.0) / n * ss);
    }
  }
  if (points > 0) {
    score.heldout_rms_mps2 = std::sqrt(sa / static_cast<double>(points));
    score.heldout_gyro_rms_radps = std::sqrt(sg / static_cast<double>(points));
  }
  return score;
}

}  // namespace boomsense::calibration
