// `boomsense attitude IN.csv`: the up direction per sample from the DCM-based
// attitude EKF (INTERFACES.md section 5, docs/attitude.md).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>

#include "boomsense/offline/attitude_csv.hpp"
#include "boomsense/attitude/dcm_ekf.hpp"
#include "boomsense/cli/numeric.hpp"
#include "command_registry.hpp"

namespace {

namespace att = boomsense::attitude;

struct AttitudeOptions {
  std::string input;
  std::string variant = "improved";
  double gyro_range_dps = 500.0;
  double accel_range_g = 8.0;
};

// The smallest of the usual full-scale settings (MPU-6050 and its kin, then
// the wider parts) that holds `peak`, else `peak` rounded up.
double range_for(double peak, std::initializer_list<double> settings) {
  for (const double r : settings)
    if (peak <= r) return r;
  return std::ceil(peak * 1.1);
}

// A reading beyond the sensor's full scale cannot happen: the range given
// (or the default) is not the one the data was recorded with, and every
// sample above it would be taken as clipped (issue 24: BROAD's trials,
// beyond +-8 g / +-500 deg/s, scored 5.09 deg instead of 0.75 with their
// ranges). Said once, naming the ranges to pass.
void warn_beyond_range(const boomsense::offline::ImuCsv& input, const AttitudeOptions& opt, double gravity_mps2) {
  constexpr double kRadToDeg = 57.29577951308232;
  constexpr double kSlack = 1.01;  // unit conversions (g = 9.81 or 9.80665) stay well inside 1 %
  double gyro_peak_dps = 0.0, accel_peak_g = 0.0;
  uint64_t beyond = 0;
  for (const boomsense::offline::ImuSample& s : input.samples) {
    const double g = s.gyro_radps.cwiseAbs().maxCoeff() * kRadToDeg;
    const double a = s.accel_mps2.cwiseAbs().maxCoeff() / gravity_mps2;
    if (!std::isfinite(g) || !std::isfinite(a)) continue;  // rejected and counted by the filter
    gyro_peak_dps = std::max(gyro_peak_dps, g);
    accel_peak_g = std::max(accel_peak_g, a);
    beyond += (g > kSlack * opt.gyro_range_dps || a > kSlack * opt.accel_range_g) ? 1 : 0;
  }
  if (beyond == 0) return;
  std::string what, pass;
  if (gyro_peak_dps > kSlack * opt.gyro_range_dps) {
    what += fmt::format("gyroscope up to {:.0f} deg/s with --gyro-range-dps {:g}", gyro_peak_dps, opt.gyro_range_dps);
    pass += fmt::format("--gyro-range-dps {:g}", range_for(gyro_peak_dps, {250, 500, 1000, 2000, 4000}));
  }
  if (accel_peak_g > kSlack * opt.accel_range_g) {
    what += fmt::format("{}accelerometer up to {:.1f} g with --accel-range-g {:g}", what.empty() ? "" : ", ",
                        accel_peak_g, opt.accel_range_g);
    pass += fmt::format("{}--accel-range-g {:g}", pass.empty() ? "" : " ",
                        range_for(accel_peak_g, {2, 4, 8, 16, 32}));
  }
  std::fprintf(stderr,
               "boomsense: warning: %s: %llu samples beyond the stated full scale, which no sensor can read (%s): "
               "each is taken as clipped; give the ranges the data was recorded with, e.g. %s\n",
               opt.input.c_str(), static_cast<unsigned long long>(beyond), what.c_str(), pass.c_str());
}

void run_attitude(const AttitudeOptions& opt) {
  att::Variant variant{};
  if (!att::parse_variant(opt.variant, variant)) {
    throw std::runtime_error("--variant: '" + opt.variant + "' is neither 'paper' nor 'improved'");
  }
  att::Params params = variant == att::Variant::kPaper ? att::paper_params() : att::improved_params();
  // The clip thresholds sit 2 % inside the sensor's full-scale range; the
  // improved variant models what clipped samples hide (docs/attitude.md).
  params.gyro_saturation_radps = 0.98 * opt.gyro_range_dps * 0.017453292519943295;
  params.accel_saturation_mps2 = 0.98 * opt.accel_range_g * params.gravity_mps2;

  const boomsense::offline::ImuCsv input = boomsense::offline::read_imu_csv_file(opt.input);
  warn_beyond_range(input, opt, params.gravity_mps2);
  att::DcmEkf filter(params);
  const att::State end = boomsense::offline::write_up_csv(input, filter, stdout);
  if (std::fflush(stdout) != 0) throw std::runtime_error("stdout: write failed");
  if (end.rejected_non_finite > 0) {
    std::fprintf(stderr, "boomsense: warning: %s: %llu samples with NaN/inf rejected (previous estimate repeated)\n",
                 opt.input.c_str(), static_cast<unsigned long long>(end.rejected_non_finite));
  }
  if (end.accel_saturated > 0 || end.gyro_saturated > 0) {
    std::fprintf(stderr, "boomsense: warning: %s: %llu accelerometer and %llu gyroscope samples clipped\n",
                 opt.input.c_str(), static_cast<unsigned long long>(end.accel_saturated),
                 static_cast<unsigned long long>(end.gyro_saturated));
  }
}

void add_attitude_command(CLI::App& app) {
  auto opt = std::make_shared<AttitudeOptions>();
  auto* cmd = app.add_subcommand("attitude", "Up vector per sample from gyroscope + accelerometer (DCM-based EKF)");
  cmd->footer(
      "IN.csv header t,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2). Prints CSV t,ux,uy,uz: the unit vector, in the\n"
      "sensor frame, that a still accelerometer would read.\n"
      "Example: boomsense attitude run.csv > up.csv\n"
      "         boomsense attitude --variant paper --gyro-range-dps 2000 --accel-range-g 16 run.csv");
  cmd->add_option("IN.csv", opt->input, "input CSV")->required();
  cmd->add_option("--variant", opt->variant, "paper (Hyyti & Visala 2015 as published) or improved")
      ->capture_default_str();
  cmd->add_option("--gyro-range-dps", opt->gyro_range_dps,
                  "gyroscope full-scale range (deg/s): readings at it are clipped")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(1.0, 10000.0));
  cmd->add_option("--accel-range-g", opt->accel_range_g,
                  "accelerometer full-scale range (g): readings at it are clipped")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0.1, 100.0));
  cmd->callback([opt] { run_attitude(*opt); });
}

BOOMSENSE_REGISTER_COMMAND("attitude", add_attitude_command);

}  // namespace
