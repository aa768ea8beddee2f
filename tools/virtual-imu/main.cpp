// boomsense-virtual-imu: one IMU package on the host (docs/firmware.md).
// The daemon edge: command line, signals, the real clock for pacing.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <thread>

#include "boomsense/cli/stop_signals.hpp"
#include "boomsense/virtual_imu/virtual_package.hpp"

#if defined(BOOMSENSE_HAVE_SIM)
#include "boomsense/crane/config.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/programme.hpp"
#include "boomsense/sim/scene.hpp"
#endif

namespace {

using boomsense::virtual_imu::FaultEvent;

struct Options {
  uint32_t serial = 0x123456;  // 1193046
  std::string pty_link;
  bool to_stdout = false;
  std::string motion = "noise";
  uint32_t seed = 1;
  std::string sim_config;
  std::string programme = "motion";
  int unit = 1;
  double rate_scale = 1.0;
  double duration_s = 0.0;
  uint32_t bus_hz = 400'000;
  std::string trigger = "poll";
  std::string firmware_version;
  std::vector<std::string> faults;
  bool stats = false;
};

int run(const Options& o) {
  using namespace boomsense::firmware;
  using namespace boomsense::virtual_imu;
  std::vector<FaultEvent> faults;
  for (const auto& f : o.faults) faults.push_back(parse_fault(f));

  MotionSource* motion = nullptr;
  StillMotion still_motion;
  NoiseMotion noise_motion(o.seed);
#if defined(BOOMSENSE_HAVE_SIM)
  std::unique_ptr<boomsense::sim::Scene> scene;
#endif
  std::unique_ptr<SimUnitMotion> sim_motion;
  if (o.motion == "still") {
    motion = &still_motion;
  } else if (o.motion == "noise") {
    motion = &noise_motion;
  } else if (o.motion == "sim") {
#if defined(BOOMSENSE_HAVE_SIM)
    if (o.sim_config.empty()) throw std::runtime_error("--motion sim needs --sim-config SIM.toml");
    namespace bs = boomsense::sim;
    const bs::SimParams params = bs::load_sim_params(o.sim_config);
    std::filesystem::path crane_path(params.crane_config);
    if (crane_path.is_relative()) crane_path = std::filesystem::path(o.sim_config).parent_path() / crane_path;
    const auto crane = boomsense::crane::load_crane_config(crane_path);
    const boomsense::crane::Kinematics kinematics(crane.geometry);
    bs::ProgrammeKind kind;
    try {
      kind = bs::parse_programme_kind(o.programme);
    } catch (const std::invalid_argument&) {
      throw std::runtime_error("--programme '" + o.programme + "': expected motion, impacts, random or still");
    }
    // The programme's own length (0); the unit keeps streaming the last pose after it.
    scene = std::make_unique<bs::Scene>(kinematics, params, bs::build_programme(kind, params, kinematics, o.seed, 0.0),
                                        o.seed);
    sim_motion = std::make_unique<SimUnitMotion>(*scene, o.unit);
    motion = sim_motion.get();
#else
    throw std::runtime_error("--motion sim: this build has no crane simulator (sim/); use still or noise");
#endif
  } else {
    throw std::runtime_error("--motion '" + o.motion + "': expected still, noise or sim");
  }

  ImuAppSettings settings;
  if (o.trigger == "status") {
    settings.use_trigger(SampleTrigger::kDataReadyStatus);
  } else if (o.trigger != "poll") {
    throw std::runtime_error("--trigger '" + o.trigger + "': expected poll or status");
  }
  if (!o.firmware_version.empty()) {
    const bool printable = std::all_of(o.firmware_version.begin(), o.firmware_version.end(),
                                       [](char c) { return c > 0x20 && c < 0x7F; });
    if (!printable || o.firmware_version.size() > 40) {
      throw std::runtime_error("--firmware-version: at most 40 printable characters, no blanks");
    }
    settings.version = o.firmware_version.c_str();
  }

  const FactoryOffsets offsets = offsets_for_serial(o.serial);
  SimClock clock(0);
  SimMpu6050 mpu(*motion, offsets.x, offsets.y, offsets.z);
  SimI2cBus bus(clock, mpu, 0x68, SimBusSettings{o.bus_hz, 0});

  std::unique_ptr<PtySerial> pty;
  std::unique_ptr<FdSerial> fd_serial;
  SerialOut* serial = nullptr;
  if (o.to_stdout) {
    fd_serial = std::make_unique<FdSerial>(1);
    serial = fd_serial.get();
    std::fprintf(stderr, "boomsense-virtual-imu: serial %u on stdout\n", o.serial);
  } else {
    pty = std::make_unique<PtySerial>(o.pty_link);
    serial = pty.get();
    std::printf("boomsense-virtual-imu: serial %u pty %s%s%s\n", o.serial, pty->slave_path().c_str(),
                o.pty_link.empty() ? "" : " link ", o.pty_link.c_str());
    std::fflush(stdout);
  }

  struct NullLed final : Led {
    void set(bool) noexcept override {}
  } led;
  struct NullWatchdog final : Watchdog {
    void kick() noexcept override {}
  } watchdog;
  ImuApp app(bus, *serial, clock, led, watchdog, settings);

  std::vector<bool> started(faults.size(), false), ended(faults.size(), false);
  const auto apply = [&](size_t i, bool on) {
    switch (faults[i].kind) {
      case FaultEvent::Kind::kMissing: bus.set_missing(on); break;
      case FaultEvent::Kind::kStuck: bus.set_sda_stuck(on, true); break;
      case FaultEvent::Kind::kShort: bus.set_sda_stuck(on, false); break;
      case FaultEvent::Kind::kHang: bus.set_hang(on); break;
      case FaultEvent::Kind::kNack:
        if (on) bus.nack_next(3);
        break;
      case FaultEvent::Kind::kReset:
        if (on) mpu.reset();
        break;
    }
  };

  // Virtual time runs rate_scale times as fast as real time; the loop sleeps
  // whenever it is ahead, so a 1 kHz unit costs little CPU.
  const auto real_start = std::chrono::steady_clock::now();
  const uint64_t end_us = o.duration_s > 0 ? static_cast<uint64_t>(o.duration_s * 1e6) : UINT64_MAX;
  uint64_t iteration = 0;
  while (!boomsense::cli::stop_requested() && clock.sim_now_us() < end_us) {
    app.step();
    clock.advance_us(2);  // CPU time of one loop iteration
    const double t_s = static_cast<double>(clock.sim_now_us()) * 1e-6;
    for (size_t i = 0; i < faults.size(); ++i) {
      if (!started[i] && t_s >= faults[i].start_s) {
        started[i] = true;
        apply(i, true);
      }
      if (started[i] && !ended[i] && faults[i].duration_s > 0 && t_s >= faults[i].start_s + faults[i].duration_s) {
        ended[i] = true;
        apply(i, false);
      }
    }
    if (fd_serial && fd_serial->broken()) break;
    if ((++iteration & 63u) == 0) {
      const auto due = real_start + std::chrono::microseconds(
                                        static_cast<int64_t>(static_cast<double>(clock.sim_now_us()) / o.rate_scale));
      if (due > std::chrono::steady_clock::now() + std::chrono::microseconds(500)) std::this_thread::sleep_until(due);
    }
  }
  if (o.stats) {
    const auto& s = app.stats();
    const double t_s = static_cast<double>(clock.sim_now_us()) * 1e-6;
    std::fprintf(stderr,
                 "boomsense-virtual-imu: %.3f s virtual, %u burst reads (%.0f/s), %u duplicates, %u frames sent "
                 "(%.1f/s), %u dropped, %u faults, %u init attempts\n",
                 t_s, s.sample_reads, s.sample_reads / t_s, s.duplicates, s.frames_sent, s.frames_sent / t_s,
                 s.frames_dropped, s.faults, s.init_attempts);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"boomsense-virtual-imu: a simulated IMU package (real firmware core, simulated MPU-6050)"};
  Options o;
  cli.add_option("--serial", o.serial, "24-bit serial number the unit reports (via equation 1)")
      ->check(CLI::Range(0u, 0xFFFFFFu));
  auto* link = cli.add_option("--pty-link", o.pty_link, "create a pty and symlink PATH to its slave");
  cli.add_flag("--stdout", o.to_stdout, "write frames to stdout instead of a pty")->excludes(link);
  cli.add_option("--motion", o.motion, "still | noise | sim")->capture_default_str();
  cli.add_option("--seed", o.seed, "noise seed")->capture_default_str();
  cli.add_option("--sim-config", o.sim_config, "crane simulator parameters, e.g. config/sim.toml (with --motion sim)");
  cli.add_option("--programme", o.programme,
                 "simulator programme: motion | impacts | random | still (with --motion sim)");
  cli.add_option("--unit", o.unit, "unit number 1..6 (with --motion sim)")->check(CLI::Range(1, 6));
  cli.add_option("--rate-scale", o.rate_scale, "virtual seconds per real second")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cli.add_option("--duration", o.duration_s, "stop after S virtual seconds (0: run until SIGINT/SIGTERM)");
  cli.add_option("--bus-hz", o.bus_hz, "simulated I2C clock")
      ->check(CLI::Range(10'000u, 3'400'000u))
      ->capture_default_str();
  cli.add_option("--trigger", o.trigger, "poll (compare, drop unchanged) | status (INT_STATUS data ready)");
  cli.add_option("--firmware-version", o.firmware_version,
                 "the firmware version the ok line reports, instead of this build's (the flasher's test bench: "
                 "the version in a package's emulated flash)");
  cli.add_option("--fault", o.faults, "inject KIND@START_S[+DURATION_S]: missing|stuck|short|hang|nack|reset");
  cli.add_flag("--stats", o.stats, "print loop statistics on stderr at exit");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  boomsense::cli::install_stop_signals(boomsense::cli::OnStopSignal::kRestart);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "boomsense-virtual-imu: error: %s\n", e.what());
    return 1;
  }
}
