// `boomsense attitude IN.csv`: the up direction per sample from the DCM-based
// attitude EKF (INTERFACES.md section 5, docs/attitude.md).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "boomsense/attitude/attitude_csv.hpp"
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

  const att::ImuCsv input = att::read_imu_csv_file(opt.input);
  att::DcmEkf filter(params);
  const att::State end = att::write_up_csv(input, filter, stdout);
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
