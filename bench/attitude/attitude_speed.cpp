// attitude_speed [--accel-range-g G --gyro-range-dps D] VARIANT REPEATS FILE.csv...:
// samples per second of DcmEkf::update() on one core, input parsed beforehand
// (so only the filter is timed). Prints one line per file:
// `file samples best_s samples_per_s checksum`. The ranges are the sensor's
// (clip detection, as `boomsense attitude`); the default is BROAD's sensor,
// +-16 g and +-2000 deg/s, as bench/attitude/broad_bench.py runs it.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "boomsense/cli/parse_error.hpp"
#include "boomsense/offline/attitude_csv.hpp"
#include "boomsense/attitude/dcm_ekf.hpp"

namespace att = boomsense::attitude;

int main(int argc, char** argv) {
  double accel_range_g = 16.0;
  double gyro_range_dps = 2000.0;
  std::string variant_name;
  int repeats = 0;
  std::vector<std::string> files;
  CLI::App app{"attitude_speed: samples per second of DcmEkf::update() on one core"};
  app.add_option("--accel-range-g", accel_range_g, "the accelerometer's range (clip detection)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--gyro-range-dps", gyro_range_dps, "the gyroscope's range (clip detection)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  att::Variant variant{};
  app.add_option("VARIANT", variant_name, "the filter's parameters: paper or improved")
      ->required()
      ->check([&variant](const std::string& name) {
        return att::parse_variant(name, variant) ? std::string() : "unknown variant '" + name + "'";
      });
  app.add_option("REPEATS", repeats, "runs of each file; the best one is timed")->required()->check(CLI::PositiveNumber);
  app.add_option("FILE", files, "attitude CSV files (boomsense attitude's input)")
      ->required()
      ->check(CLI::ExistingFile);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return boomsense::cli::exit_for(app, e, "attitude_speed");  // one line, exit 2, as before CLI11
  }
  att::Params params = variant == att::Variant::kPaper ? att::paper_params() : att::improved_params();
  params.gyro_saturation_radps = 0.98 * gyro_range_dps * 0.017453292519943295;
  params.accel_saturation_mps2 = 0.98 * accel_range_g * params.gravity_mps2;
  try {
    for (const std::string& file : files) {
      const boomsense::offline::ImuCsv input = boomsense::offline::read_imu_csv_file(file);
      double best_s = 1e300;
      double checksum = 0.0;  // keeps the optimiser from dropping the loop
      for (int r = 0; r < repeats; ++r) {
        att::DcmEkf filter(params);
        const auto start = std::chrono::steady_clock::now();
        for (const boomsense::offline::ImuSample& s : input.samples)
          checksum += filter.update(s.t_s, s.gyro_radps, s.accel_mps2).up.z();
        const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (elapsed_s < best_s) best_s = elapsed_s;
      }
      const double n = static_cast<double>(input.samples.size());
      std::printf("%s %zu %.6f %.0f %.3g\n", file.c_str(), input.samples.size(), best_s, n / best_s, checksum);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "attitude_speed: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
