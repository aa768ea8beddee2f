// `boomsense sim`: the crane and sensor simulator (docs/simulator.md).
// Live mode is the daemon edge: it reads the real clock for pacing.
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "boomsense/cli/numeric.hpp"
#include "boomsense/cli/stop_signals.hpp"
#include "boomsense/crane/config.hpp"
#include "boomsense/protocol/frame.hpp"
#include "boomsense/sim/can_bus.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/rng.hpp"
#include "boomsense/sim/scene.hpp"
#include "boomsense/sim/session.hpp"
#include "command_registry.hpp"

namespace {

struct SimArgs {
  std::string config = "config/sim.toml";
  std::string crane;
  std::string out;
  std::string programme = "motion";
  uint64_t seed = 1;
  int64_t hardware_seed = -1;  // < 0: session.hardware_seed of the config
  double duration_s = 0.0;
  bool list_params = false;
  bool live = false;
  std::string pty_dir;
  double speed = 1.0;
};


// A pseudo-terminal pair: we write frames to the master; a server opens the
// slave as its serial device. We keep the slave open (raw) ourselves so the
// master never sees a hang-up while no server is attached.
struct Pty {
  int master = -1;
  int slave = -1;
  std::string path;
  uint64_t dropped = 0;
};

Pty open_pty() {
  Pty p;
  p.master = posix_openpt(O_RDWR | O_NOCTTY);
  if (p.master < 0 || grantpt(p.master) != 0 || unlockpt(p.master) != 0) {
    throw std::runtime_error(std::string("sim --live: cannot open a pseudo-terminal: ") + std::strerror(errno));
  }
  const char* name = ptsname(p.master);
  if (name == nullptr) throw std::runtime_error("sim --live: ptsname failed");
  p.path = name;
  p.slave = ::open(name, O_RDWR | O_NOCTTY);
  if (p.slave < 0) throw std::runtime_error("sim --live: cannot open " + p.path + ": " + std::strerror(errno));
  termios t{};
  tcgetattr(p.slave, &t);
  cfmakeraw(&t);
  tcsetattr(p.slave, TCSANOW, &t);
  fcntl(p.master, F_SETFL, fcntl(p.master, F_GETFL) | O_NONBLOCK);
  return p;
}

int64_t utc_now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Streams six units' frames into ptys and the ECU's CAN frames as a candump
// stream on stdout, paced by the real clock (times `speed`).
void run_live(const SimArgs& a, const boomsense::sim::SimParams& params, const boomsense::crane::CraneConfig& crane) {
  namespace bs = boomsense::sim;
  if (!(a.speed > 0)) throw std::runtime_error("sim --live: --speed must be > 0");
  const boomsense::crane::Kinematics kin(crane.geometry);
  bs::ProgrammeKind kind;
  try {
    kind = bs::parse_programme_kind(a.programme);
  } catch (const std::invalid_argument&) {
    throw std::runtime_error("sim --live: --programme '" + a.programme + "' is not one of " +
                             bs::programme_kind_names());
  }
  // Until stopped (--duration 0): eight hours of the programme, repeated and
  // reshuffled, so a demo keeps moving; a pose then holds.
  const double programme_s = a.duration_s > 0 ? a.duration_s : (kind == bs::ProgrammeKind::kStill ? 0.0 : 8 * 3600.0);
  bs::Scene scene(kin, params, bs::build_programme(kind, params, kin, a.seed, programme_s), a.seed);
  const auto hw = bs::draw_hardware(params, crane, a.seed);
  bs::LiveFrames frames(params, hw, scene, a.seed);
  std::vector<Pty> ptys;
  for (const auto& dev : hw.units) {
    ptys.push_back(open_pty());
    std::string where = ptys.back().path;
    if (!a.pty_dir.empty()) {
      std::filesystem::create_directories(a.pty_dir);
      const auto link = std::filesystem::path(a.pty_dir) / ("unit" + std::to_string(dev.unit));
      std::error_code ec;
      std::filesystem::remove(link, ec);  // our own link from an earlier run
      std::filesystem::create_symlink(ptys.back().path, link);
      where += " link " + link.string();
    }
    std::fprintf(stderr, "boomsense sim: unit %d serial %u pty %s\n", dev.unit, dev.serial, where.c_str());
  }
  boomsense::cli::install_stop_signals(boomsense::cli::OnStopSignal::kRestart);
  // The ECU and the other devices on the bus (sim/can_bus.hpp), stamped with
  // the real UTC clock when written.
  bs::CanTraffic bus(
      params.can, scene.instance().ecu,
      [&scene](double t) {
        const auto q = scene.joint_tracks(t);
        return std::array<double, 4>{q.q1_rad, q.q2_rad, q.q3_rad, q.q4_m};
      },
      bs::stream_seed(a.seed, 501));
  bs::CanFrame can = bus.next();
  const auto start = std::chrono::steady_clock::now();
  auto item = frames.next();
  while (!boomsense::cli::stop_requested() && (a.duration_s <= 0 || item.t_s < a.duration_s)) {
    const double t_next = std::min(item.t_s, can.t_s);
    const auto due = start + std::chrono::duration<double>(t_next / a.speed);
    if (std::chrono::steady_clock::now() < due) std::this_thread::sleep_until(due);
    if (can.t_s <= item.t_s) {
      const int64_t us = utc_now_us();
      const std::string line = fmt::format("({}.{:06d}) can0 {}\n", us / 1000000, us % 1000000, can.frame);
      std::fwrite(line.data(), 1, line.size(), stdout);
      std::fflush(stdout);
      can = bus.next();
      continue;
    }
    uint8_t bytes[boomsense::protocol::kFrameSize];
    boomsense::protocol::encode_frame(item.frame, bytes);
    Pty& p = ptys[static_cast<size_t>(item.unit - 1)];
    if (::write(p.master, bytes, sizeof bytes) != static_cast<ssize_t>(sizeof bytes))
      ++p.dropped;  // full: as a USB stall
    item = frames.next();
  }
  for (size_t i = 0; i < ptys.size(); ++i) {
    std::fprintf(stderr, "boomsense sim: unit %zu: %llu frames dropped (pty full)\n", i + 1,
                 static_cast<unsigned long long>(ptys[i].dropped));
    ::close(ptys[i].master);
    ::close(ptys[i].slave);
  }
}

void print_params() {
  std::printf("| parameter | default | unit | limits | source or reason |\n|---|---|---|---|---|\n");
  for (const auto& p : boomsense::sim::describe_params()) {
    const std::string name = p.section.empty() ? p.key : p.section + "." + p.key;
    std::printf("| `%s` | %s | %s | %s | %s |\n", name.c_str(), p.default_text.c_str(), p.unit.c_str(),
                p.limits_text.c_str(), p.reason.c_str());
  }
}

void run_sim(const SimArgs& a, const std::string& command_line) {
  namespace bs = boomsense::sim;
  if (a.list_params) {
    print_params();
    return;
  }
  if (a.out.empty() && !a.live) throw std::runtime_error("sim: --out DIR is required");
  if (a.duration_s < 0) throw std::runtime_error("sim: --duration must be >= 0");
  bs::SimParams params = bs::load_sim_params(a.config);
  if (a.hardware_seed >= 0) params.session.hardware_seed = static_cast<uint64_t>(a.hardware_seed);
  std::filesystem::path crane_path = a.crane;
  if (crane_path.empty()) {
    crane_path = std::filesystem::path(params.crane_config);
    if (crane_path.is_relative()) crane_path = std::filesystem::path(a.config).parent_path() / crane_path;
  }
  const auto crane = boomsense::crane::load_crane_config(crane_path);
  if (a.live) {
    run_live(a, params, crane);
    return;
  }
  bs::SessionOptions o;
  o.seed = a.seed;
  o.duration_s = a.duration_s;
  o.out_dir = a.out;
  o.command_line = command_line;
  bs::SessionSummary sum;
  if (a.programme == "calibration") {
    sum = bs::run_calibration(params, crane, o);
  } else if (a.programme == "dataset") {
    sum = bs::run_dataset(params, crane, o, params.session.hardware_seed);
  } else {
    try {
      o.kind = bs::parse_programme_kind(a.programme);
    } catch (const std::invalid_argument&) {
      throw std::runtime_error("sim: --programme '" + a.programme + "' is not one of " + bs::programme_kind_names() +
                               ", calibration, dataset");
    }
    sum = bs::run_session(params, crane, o);
  }
  std::fprintf(stderr, "boomsense sim: %s, %.1f s, %llu frames (%llu lost), %zu impacts -> %s\n", a.programme.c_str(),
               sum.duration_s, static_cast<unsigned long long>(sum.frames), static_cast<unsigned long long>(sum.lost),
               sum.impacts, a.out.c_str());
}

void add_sim_command(CLI::App& app) {
  auto args = std::make_shared<SimArgs>();
  auto* cmd = app.add_subcommand("sim", "Simulate the crane and its IMU packages: recordings, CAN log, truth");
  cmd->add_option("--config", args->config, "simulator parameters (TOML)")->capture_default_str();
  cmd->add_option("--crane", args->crane, "crane TOML (default: crane_config of --config)");
  cmd->add_option("--out", args->out, "output directory (created; existing files are never overwritten)");
  cmd->add_option("--seed", args->seed, "random seed; the same seed gives byte-identical output")
      ->capture_default_str();
  cmd->add_option("--hardware-seed", args->hardware_seed,
                  "the crane instance's seed (units, mounting, boom, hydraulics, waves, ECU); default: "
                  "session.hardware_seed of --config")
      ->check(boomsense::cli::in_range(0, 4294967295.0));
  cmd->add_option("--duration", args->duration_s,
                  "seconds (0: the programme's own length; calibration and dataset: per still pose)")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0.0, 86400.0));
  cmd->add_option("--programme", args->programme, "motion | drive | calibration | impacts | random | still | dataset")
      ->capture_default_str();
  cmd->add_flag("--list-params", args->list_params, "print every parameter as a Markdown table and exit");
  cmd->add_flag("--live", args->live,
                "stream frames into six pseudo-terminals (names on stderr) and CAN as candump lines on stdout");
  cmd->add_option("--pty-dir", args->pty_dir, "--live: also make symlinks DIR/unit1..unit6 to the ptys");
  cmd->add_option("--speed", args->speed, "--live: simulated seconds per real second")
      ->capture_default_str()
      ->check(boomsense::cli::in_range(0.01, 1000.0));
  cmd->footer(
      "Examples:\n"
      "  boomsense sim --config config/sim.toml --seed 7 --duration 600 --out out/motion\n"
      "  boomsense sim --programme calibration --out out/calib\n"
      "  boomsense sim --programme impacts --out out/impacts\n"
      "  boomsense sim --programme dataset --seed 7 --hardware-seed 3 --out out/crane3   # crane-dev's layout\n"
      "  boomsense sim --live --pty-dir /tmp/boom --duration 60 > can.log");
  cmd->callback([args, cmd] {
    std::string line = "boomsense sim";
    for (const auto& o : cmd->get_options()) {
      if (o->count() > 0 && o->get_name() != "--help") {
        line += " " + o->get_name();
        for (const auto& r : o->results()) line += " " + r;
      }
    }
    run_sim(*args, line);
  });
}

BOOMSENSE_REGISTER_COMMAND("sim", add_sim_command);

}  // namespace
