// attitude_eval [--clip-accel-g G] [--clip-gyro-dps D] BROAD_DIR [key=value,...]...:
// inclination RMSE (deg) of the improved (or paper) DcmEkf on every BROAD
// trial, for each parameter set given, in one process (trials are parsed
// once). For exploring parameters; the figures in docs/performance.md come
// from run_broad.sh.
// --clip-accel-g / --clip-gyro-dps clip every input axis at +-G * 9.81 m/s^2
// and +-D deg/s, as an MPU-6050 set to that range would (its registers
// saturate per axis).
// Keys: variant=paper|improved, accel_range_g and gyro_range_dps (the ranges
// the filter is told, as `boomsense attitude --accel-range-g/--gyro-range-dps`;
// default 16 g and 2000 deg/s, BROAD's sensor) and the Params members named
// in kKeys.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "boomsense/cli/parse_error.hpp"
#include "boomsense/offline/attitude_csv.hpp"
#include "boomsense/attitude/dcm_ekf.hpp"

namespace att = boomsense::attitude;

namespace {

struct Truth {
  std::vector<att::Vector3> up;
  std::vector<int> moving;
};

Truth read_truth(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  Truth t;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    std::string f[5];
    ss >> f[0] >> f[1] >> f[2] >> f[3] >> f[4];
    t.up.emplace_back(std::stod(f[1]), std::stod(f[2]), std::stod(f[3]));
    t.moving.push_back(std::stoi(f[4]));
  }
  return t;
}

const std::vector<std::pair<std::string, double att::Params::*>> kKeys = {
    {"dcm_process_var_per_s", &att::Params::dcm_process_var_per_s},
    {"bias_process_var_radps2_per_s", &att::Params::bias_process_var_radps2_per_s},
    {"initial_bias_var_radps2", &att::Params::initial_bias_var_radps2},
    {"accel_var_mps2sq_s", &att::Params::accel_var_mps2sq_s},
    {"accel_var_gain_mps2_s", &att::Params::accel_var_gain_mps2_s},
    {"transient_ref_mps2", &att::Params::transient_ref_mps2},
    {"accel_lowpass_damping", &att::Params::accel_lowpass_damping},
    {"raw_accel_var_mps2sq_s", &att::Params::raw_accel_var_mps2sq_s},
    {"accel_lowpass_tau_s", &att::Params::accel_lowpass_tau_s},
    {"rest_gyro_radps", &att::Params::rest_gyro_radps},
    {"rest_accel_mps2", &att::Params::rest_accel_mps2},
    {"rest_min_s", &att::Params::rest_min_s},
    {"rest_filter_tau_s", &att::Params::rest_filter_tau_s},
    {"rest_bias_var_radps2_s", &att::Params::rest_bias_var_radps2_s},
    {"gravity_mps2", &att::Params::gravity_mps2},
    {"clip_rel_sd", &att::Params::clip_rel_sd},
};

att::Params parse_params(const std::string& spec) {
  att::Params p = att::improved_params();
  std::istringstream ss(spec);
  std::string kv;
  std::vector<std::pair<std::string, std::string>> items;
  while (std::getline(ss, kv, ',')) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) continue;
    items.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
  }
  for (const auto& [k, v] : items) {
    if (k == "variant" && v == "paper") p = att::paper_params();
  }
  double accel_range_g = 16.0;
  double gyro_range_dps = 2000.0;
  for (const auto& [k, v] : items) {
    if (k == "variant") continue;
    if (k == "accel_range_g") {
      accel_range_g = std::stod(v);
      continue;
    }
    if (k == "gyro_range_dps") {
      gyro_range_dps = std::stod(v);
      continue;
    }
    bool found = false;
    for (const auto& [name, member] : kKeys) {
      if (name == k) {
        p.*member = std::stod(v);
        found = true;
      }
    }
    if (!found) throw std::runtime_error("unknown key " + k);
  }
  // As cmd_attitude.cpp: the clip thresholds sit 2 % inside the range.
  p.gyro_saturation_radps = 0.98 * gyro_range_dps * 0.017453292519943295;
  p.accel_saturation_mps2 = 0.98 * accel_range_g * 9.81;
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  double clip_accel_g = 0.0;
  double clip_gyro_dps = 0.0;
  std::string broad_dir;
  std::vector<std::string> specs;
  CLI::App app{"attitude_eval: inclination RMSE of DcmEkf on every BROAD trial, per parameter set"};
  app.add_option("--clip-accel-g", clip_accel_g, "clip each accelerometer axis at +-G (0: no clipping)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--clip-gyro-dps", clip_gyro_dps, "clip each gyroscope axis at +-D deg/s (0: no clipping)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("BROAD_DIR", broad_dir, "folder of the trials' *_input.csv and *_truth.csv")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("SPEC", specs, "parameter sets key=value,... (none: the defaults)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return boomsense::cli::exit_for(app, e, "attitude_eval");  // one line, exit 2, as before CLI11
  }
  const double clip_accel_mps2 = clip_accel_g * 9.81;
  const double clip_gyro_radps = clip_gyro_dps * 0.017453292519943295;
  try {
    std::vector<std::string> names;
    std::vector<boomsense::offline::ImuCsv> inputs;
    std::vector<Truth> truths;
    std::vector<std::string> paths;
    for (const auto& e : std::filesystem::directory_iterator(broad_dir)) {
      const std::string p = e.path().string();
      if (p.size() > 10 && p.substr(p.size() - 10) == "_input.csv") paths.push_back(p);
    }
    std::sort(paths.begin(), paths.end());
    for (const auto& p : paths) {
      inputs.push_back(boomsense::offline::read_imu_csv_file(p));
      for (boomsense::offline::ImuSample& s : inputs.back().samples) {
        if (clip_accel_mps2 > 0.0) s.accel_mps2 = s.accel_mps2.cwiseMax(-clip_accel_mps2).cwiseMin(clip_accel_mps2);
        if (clip_gyro_radps > 0.0) s.gyro_radps = s.gyro_radps.cwiseMax(-clip_gyro_radps).cwiseMin(clip_gyro_radps);
      }
      truths.push_back(read_truth(p.substr(0, p.size() - 10) + "_truth.csv"));
      names.push_back(std::filesystem::path(p).filename().string().substr(0, 2));
    }
    if (specs.empty()) specs.emplace_back("");
    // EVAL_DEBUG=K prints trial K's errors every EVAL_EVERY (50) samples.
    const long debug_trial = std::getenv("EVAL_DEBUG") != nullptr ? std::atol(std::getenv("EVAL_DEBUG")) : -1;
    const std::size_t debug_every = std::getenv("EVAL_EVERY") != nullptr
                                        ? std::max<std::size_t>(1, std::strtoul(std::getenv("EVAL_EVERY"), nullptr, 10))
                                        : 50;
    for (const auto& spec : specs) {
      const att::Params params = parse_params(spec);
      double sum = 0.0;
      std::string line;
      for (std::size_t k = 0; k < inputs.size(); ++k) {
        att::DcmEkf f(params);
        double se = 0.0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < inputs[k].samples.size(); ++i) {
          const auto& s = inputs[k].samples[i];
          const att::Output o = f.update(s.t_s, s.gyro_radps, s.accel_mps2);
          const att::Vector3& u = truths[k].up[i];
          if (truths[k].moving[i] != 1 || !std::isfinite(u.x())) continue;
          const double c = std::clamp(o.up.normalized().dot(u.normalized()), -1.0, 1.0);
          const double a = std::acos(c) * 57.29577951308232;
          se += a * a;
          ++n;
          if (debug_trial == static_cast<long>(k) && i % debug_every == 0) {
            const double az = std::acos(std::clamp(o.accel_used_mps2.normalized().dot(u.normalized()), -1.0, 1.0)) *
                              57.29577951308232;
            const double araw =
                std::acos(std::clamp(s.accel_mps2.normalized().dot(u.normalized()), -1.0, 1.0)) * 57.29577951308232;
            std::printf("%.2f est=%.3f z=%.3f raw=%.3f w=%.3f\n", s.t_s, a, az, araw, s.gyro_radps.norm());
          }
        }
        const double rmse = std::sqrt(se / static_cast<double>(n));
        sum += rmse;
        char buf[32];
        std::snprintf(buf, sizeof buf, " %s=%.3f", names[k].c_str(), rmse);
        line += buf;
      }
      std::printf("mean=%.4f%s  [%s]\n", sum / static_cast<double>(inputs.size()), line.c_str(), spec.c_str());
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "attitude_eval: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
