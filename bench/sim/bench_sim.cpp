// bench_sim [SECONDS] [PROGRAMME]: simulates SECONDS (default 600) of the
// motion programme for six units and writes every dataset to a temporary
// folder (removed afterwards). Prints CPU and wall time for the whole session
// and for the recording alone (the frames without writing).
#include <sys/resource.h>

#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "boomsense/crane/config.hpp"
#include "boomsense/sim/scene.hpp"
#include "boomsense/sim/session.hpp"

namespace {
double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}
double wall_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

int main(int argc, char** argv) {
  namespace bs = boomsense::sim;
  const double seconds = argc > 1 ? std::atof(argv[1]) : 600.0;
  const std::string programme = argc > 2 ? argv[2] : "motion";
  const bs::SimParams params = bs::load_sim_params(std::filesystem::path(BOOMSENSE_SOURCE_DIR) / "config/sim.toml");
  const auto crane =
      boomsense::crane::load_crane_config(std::filesystem::path(BOOMSENSE_SOURCE_DIR) / "config/crane.toml");

  // 1. Frames only: physics + sensor + timing models, rows formatted, not written.
  {
    const boomsense::crane::Kinematics kin(crane.geometry);
    const double c0 = cpu_s(), w0 = wall_s();
    bs::Scene scene(kin, params, bs::build_programme(bs::parse_programme_kind(programme), params, kin, 1, seconds), 1);
    const auto hw = bs::draw_hardware(params, crane, 1);
    bs::RecordingGenerator gen(params, hw, scene, 1, 0.0, seconds, 1700000000LL * 1000000);
    boomsense::protocol::RecordingRow row;
    size_t rows = 0, bytes = 0;
    while (gen.next(row)) {
      bytes += boomsense::protocol::format_recording_row(row).size();
      ++rows;
    }
    std::printf("frames only : %.0f s simulated, %zu rows, %.1f MB: cpu %.2f s, wall %.2f s\n", seconds, rows,
                static_cast<double>(bytes) / 1e6, cpu_s() - c0, wall_s() - w0);
  }
  // 2. The whole session as `boomsense sim` writes it.
  {
    const auto dir = std::filesystem::temp_directory_path() / ("bench_sim_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    bs::SessionOptions o;
    o.kind = bs::parse_programme_kind(programme);
    o.seed = 1;
    o.duration_s = seconds;
    o.out_dir = dir;
    const double c0 = cpu_s(), w0 = wall_s();
    const auto sum = bs::run_session(params, crane, o);
    const double cpu = cpu_s() - c0, wall = wall_s() - w0;
    uintmax_t bytes = 0;
    for (const auto& f : sum.files) bytes += std::filesystem::file_size(f);
    std::printf("full session: %.0f s simulated, %llu frames, %zu files, %.1f MB: cpu %.2f s, wall %.2f s\n",
                sum.duration_s, static_cast<unsigned long long>(sum.frames), sum.files.size(),
                static_cast<double>(bytes) / 1e6, cpu, wall);
    std::filesystem::remove_all(dir);
  }
  return 0;
}
