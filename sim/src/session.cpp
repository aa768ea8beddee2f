#include "boomsense/sim/session.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "boomsense/sim/can_bus.hpp"
#include "boomsense/sim/rng.hpp"
#include "boomsense/sim/scene.hpp"
#include "levels.hpp"
#include "session_io.hpp"

namespace boomsense::sim {
namespace {

using namespace io;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// Stream ids of stream_seed(): each kind of randomness has its own.
constexpr uint64_t kStreamUnit = 100, kStreamServer = 300, kStreamBursts = 400, kStreamCan = 500, kStreamFrames = 600,
                   kStreamReference = 700, kStreamCalib = 800, kStreamCrystal = 900, kStreamStalls = 950,
                   kStreamLevels = 960;

std::vector<Burst> draw_bursts(const TimingParams& p, uint64_t seed, double t_end_s) {
  std::vector<Burst> bursts;
  if (p.burst_rate_per_s <= 0) return bursts;
  Rng rng(stream_seed(seed, kStreamBursts));
  for (double t = rng.exponential(1.0 / p.burst_rate_per_s); t < t_end_s;
       t += rng.exponential(1.0 / p.burst_rate_per_s)) {
    bursts.push_back(
        {t, p.burst_duration_s * rng.uniform(0.5, 1.5), p.burst_extra_delay_max_s * rng.uniform(0.2, 1.0)});
  }
  return bursts;
}

// Per server: intervals in which it reads none of its USB ports.
std::array<std::vector<Burst>, 3> draw_stalls(const TimingParams& p, uint64_t seed, double t_end_s) {
  std::array<std::vector<Burst>, 3> stalls;
  if (p.stall_rate_per_s <= 0) return stalls;
  for (size_t s = 0; s < 3; ++s) {
    Rng rng(stream_seed(seed, kStreamStalls + s));
    for (double t = rng.exponential(1.0 / p.stall_rate_per_s); t < t_end_s;
         t += rng.exponential(1.0 / p.stall_rate_per_s)) {
      const double d = rng.uniform(p.stall_s);
      stalls[s].push_back({t, d, 0.0});
      t += d;
    }
  }
  return stalls;
}

nlohmann::json matrix_json(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}

void write_units_json(const std::filesystem::path& path, const Hardware& hw, const SessionOptions& o,
                      const std::array<ThermalModel, 6>* thermal, const CraneInstance& crane,
                      std::vector<std::filesystem::path>& files) {
  nlohmann::json j;
  j["generator"] = "boomsense sim";
  j["seed"] = o.seed;
  j["command"] = o.command_line;
  j["bias_model"] =
      "b(T) = c0 + c1 dT + c2 dT^2 + c3 dT^3 (dT = T - T_ref); measured = DLPF(diag(1 + tempco dT) gain * true + "
      "nonlinearity + G_g f + b(T)) + noise (docs/simulator.md)";
  for (const auto& u : hw.units) {
    nlohmann::json ju;
    ju["unit"] = u.unit;
    ju["serial"] = u.serial;
    ju["server"] = u.server;
    ju["crystal_ppm"] = u.crystal_ppm;
    ju["counter0_us"] = u.counter0_us;
    ju["phase_s"] = u.phase_s;
    ju["accel_gain"] = matrix_json(u.errors.accel_gain);
    ju["gyro_gain"] = matrix_json(u.errors.gyro_gain);
    ju["accel_bias_coef_mps2"] = u.errors.accel_bias_coef;
    ju["gyro_bias_coef_radps"] = u.errors.gyro_bias_coef;
    ju["reference_temp_degC"] = u.errors.reference_temp_degC;
    ju["accel_bias_cubic_mps2_per_degC3"] = u.errors.accel_bias_cubic;
    ju["gyro_bias_cubic_radps_per_degC3"] = u.errors.gyro_bias_cubic;
    ju["accel_gain_tempco_per_degC"] = u.errors.accel_gain_tempco;
    ju["gyro_gain_tempco_per_degC"] = u.errors.gyro_gain_tempco;
    ju["gyro_g_sensitivity_radps_per_mps2"] = matrix_json(u.errors.gyro_g_sensitivity);
    ju["accel_nonlinearity"] = u.errors.accel_nonlinearity;
    ju["gyro_nonlinearity"] = u.errors.gyro_nonlinearity;
    ju["crystal_tempco_ppm_per_degC"] = u.crystal_tempco_ppm_per_degC;
    ju["crystal_cubic_ppm_per_degC3"] = u.crystal_cubic_ppm_per_degC3;
    const auto& m = crane.mounting[static_cast<size_t>(u.unit - 1)];
    ju["mounting_angles_rad_xyz"] = m.angles_rad;
    ju["mounting_offset_m"] = {m.offset_m.x(), m.offset_m.y(), m.offset_m.z()};
    ju["wave_mount_frequency_hz"] = crane.waves.mount_frequency_hz[static_cast<size_t>(u.unit - 1)];
    ju["wave_mount_damping_ratio"] = crane.waves.mount_damping_ratio[static_cast<size_t>(u.unit - 1)];
    if (thermal != nullptr) {
      const auto& t = (*thermal)[static_cast<size_t>(u.unit - 1)];
      ju["thermal"] = {
          {"start_degC", t.start_degC}, {"settle_degC", t.settle_degC}, {"time_constant_s", t.time_constant_s}};
    }
    j["units"].push_back(ju);
  }
  for (size_t s = 0; s < hw.servers.size(); ++s) {
    j["servers"].push_back(
        {{"server", s}, {"offset_s", hw.servers[s].offset_s}, {"drift_ppm", hw.servers[s].drift_ppm}});
  }
  const auto& b = crane.boom;
  j["boom"] = {{"enabled", b.enabled},
               {"inner_mass_kg_per_m", b.inner_mass_kg_per_m},
               {"outer_mass_kg_per_m", b.outer_mass_kg_per_m},
               {"inner_ei_nm2", b.inner_ei_nm2},
               {"outer_ei_nm2", b.outer_ei_nm2},
               {"tool_mass_kg", b.tool_mass_kg},
               {"column_stiffness_nm_per_rad", b.column_stiffness_nm_per_rad},
               {"telescope_play_rad", b.telescope_play_rad}};
  for (size_t k = 0; k < 4; ++k) {
    j["hydraulics"].push_back({{"joint", k + 1},
                               {"frequency_hz", crane.hydraulics[k].frequency_hz},
                               {"damping_ratio", crane.hydraulics[k].damping_ratio}});
  }
  j["waves"] = {{"kappa_m_per_sqrt_s", crane.waves.kappa_m_per_sqrt_s},
                {"attenuation_length_m", crane.waves.attenuation_length_m},
                {"loss_factor", crane.waves.loss_factor},
                {"joint_transmission_pivot_pads_elbow_lift_slew", crane.waves.joint_transmission}};
  j["ecu"] = {{"offset_rad_rad_rad_m", crane.ecu.offset},
              {"scale", crane.ecu.scale},
              {"filter_time_constant_s", crane.ecu.filter_time_constant_s},
              {"processing_delay_s", crane.ecu.processing_delay_s},
              {"crystal_ppm", crane.ecu.crystal_ppm}};
  File f = create_new(path, files);
  put(f.get(), j.dump(2) + "\n");
  finish(f, path);
}

}  // namespace

namespace {
void draw_crystal(const TimingParams& tm, Rng& rng, UnitDevice& d) {
  d.crystal_ppm = rng.uniform(-tm.crystal_ppm_max, tm.crystal_ppm_max);
  d.crystal_tempco_ppm_per_degC = rng.uniform(-1.0, 1.0) * tm.crystal_tempco_max_ppm_per_degC;
  d.crystal_cubic_ppm_per_degC3 = tm.crystal_cubic_ppm_per_degC3;
}
}  // namespace

Hardware draw_hardware(const SimParams& p, const crane::CraneConfig& crane, uint64_t seed) {
  Hardware hw;
  const auto& tm = p.timing;
  // The units themselves (crystal, IMU errors) come from the hardware seed;
  // what differs per power-on (counter offset, sample phase) from --seed.
  const auto hardware_seed = p.session.hardware_seed;
  for (int u = 1; u <= 6; ++u) {
    Rng rng(stream_seed(hardware_seed, kStreamUnit + static_cast<uint64_t>(u)));
    Rng power_on(stream_seed(seed, kStreamUnit + 100u + static_cast<uint64_t>(u)));
    UnitDevice& d = hw.units[static_cast<size_t>(u - 1)];
    d.unit = u;
    const auto it = crane.serial_by_unit.find(u);
    d.serial = it != crane.serial_by_unit.end() ? it->second : 0x123456u + static_cast<uint32_t>(u - 1);
    d.crystal_ppm = rng.uniform(-tm.crystal_ppm_max, tm.crystal_ppm_max);
    d.counter0_us = tm.random_power_on ? static_cast<uint32_t>(power_on.next_u64() >> 32) : 0u;
    d.phase_s = power_on.uniform(0.0, 1.0 / tm.sample_rate_hz);
    d.server = u <= 2 ? 1 : (u <= 4 ? 2 : 0);  // thesis 3.2.4 cabling
    d.errors = draw_imu_errors(p.imu, rng);
    d.errors.sample_rate_hz = tm.sample_rate_hz;
    Rng crystal(stream_seed(hardware_seed, kStreamCrystal + static_cast<uint64_t>(u)));
    const double ppm = d.crystal_ppm;
    draw_crystal(tm, crystal, d);
    d.crystal_ppm = ppm;
  }
  for (size_t s = 1; s < 3; ++s) {
    Rng rng(stream_seed(seed, kStreamServer + s));
    hw.servers[s].offset_s = rng.uniform(-tm.mini_pc_clock_offset_max_s, tm.mini_pc_clock_offset_max_s);
    hw.servers[s].drift_ppm = rng.uniform(-tm.mini_pc_clock_drift_ppm_max, tm.mini_pc_clock_drift_ppm_max);
  }
  return hw;
}

UnitDevice draw_spare_unit(const SimParams& p, int unit, uint32_t serial, uint64_t seed) {
  const auto& tm = p.timing;
  const auto hardware_seed = p.session.hardware_seed;
  Rng rng(stream_seed(hardware_seed, kStreamUnit + static_cast<uint64_t>(unit)));
  Rng power_on(stream_seed(seed, kStreamUnit + 100u + static_cast<uint64_t>(unit)));
  UnitDevice d;
  d.unit = unit;
  d.serial = serial;
  draw_crystal(tm, rng, d);
  d.counter0_us = tm.random_power_on ? static_cast<uint32_t>(power_on.next_u64() >> 32) : 0u;
  d.phase_s = power_on.uniform(0.0, 1.0 / tm.sample_rate_hz);
  d.server = 0;  // on the bench: the laptop's USB
  d.errors = draw_imu_errors(p.imu, rng);
  d.errors.sample_rate_hz = tm.sample_rate_hz;
  return d;
}

struct RecordingGenerator::Stream {
  const TimingParams* tp = nullptr;
  UnitDevice dev;
  ServerClock clock;
  UnitMotionSource* source = nullptr;
  Mpu6050Model mpu;
  Rng rng;
  const std::vector<Burst>* bursts = nullptr;
  const std::vector<Burst>* stalls = nullptr;
  size_t burst_cursor = 0, stall_cursor = 0;
  double t0_s = 0, t_end_s = 0, rate_hz = 1000;
  double t_local_s = 0.0;  // true time of sample k since t0_s
  double device0_s = 0.0;  // device time of sample 0 since power-on
  int64_t epoch_us = 0;
  uint64_t k = 0;  // next sample index
  double t_server_s = -1e9, t_client_s = -1e9;
  bool has_row = false;
  protocol::RecordingRow row;
  uint64_t sent = 0, lost = 0;

  Stream(const TimingParams& t, const UnitDevice& d, const ServerClock& c, UnitMotionSource& s, uint64_t seed)
      : tp(&t),
        dev(d),
        clock(c),
        source(&s),
        mpu(d.errors, stream_seed(seed, kStreamFrames + 2u * static_cast<uint64_t>(d.unit))),
        rng(stream_seed(seed, kStreamFrames + 2u * static_cast<uint64_t>(d.unit) + 1u)) {}

  double burst_extra(double t) {
    if (bursts == nullptr) return 0.0;
    while (burst_cursor < bursts->size() && (*bursts)[burst_cursor].start_s + (*bursts)[burst_cursor].duration_s < t)
      ++burst_cursor;
    if (burst_cursor >= bursts->size()) return 0.0;
    const Burst& b = (*bursts)[burst_cursor];
    if (t < b.start_s) return 0.0;
    return b.extra_delay_s * (1.0 - (t - b.start_s) / b.duration_s);  // queue drains linearly
  }
  // A stalled server reads the frame when the stall ends.
  double after_stall(double t) {
    if (stalls == nullptr) return t;
    while (stall_cursor < stalls->size() && (*stalls)[stall_cursor].start_s + (*stalls)[stall_cursor].duration_s < t)
      ++stall_cursor;
    if (stall_cursor >= stalls->size()) return t;
    const Burst& s = (*stalls)[stall_cursor];
    return t >= s.start_s ? s.start_s + s.duration_s : t;
  }

  // Advances to the next delivered frame; false at the end of the session.
  bool advance() {
    while (true) {
      if (t_local_s >= t_end_s - t0_s) return has_row = false;
      const double t_true = t0_s + t_local_s;
      const SensorTruth truth = source->sample(dev.unit, t_local_s);
      const RawImuSample raw = mpu.measure(truth);
      // Counter: power-on offset + elapsed device microseconds + poll latency, mod 2^32.
      const double device_s = device0_s + static_cast<double>(k) / rate_hz;
      const auto jitter_us = static_cast<uint64_t>(rng.uniform(0.0, tp->poll_jitter_us));
      const uint64_t counter =
          static_cast<uint64_t>(dev.counter0_us) + static_cast<uint64_t>(std::llround(device_s * 1e6)) + jitter_us;
      // The next sample comes one device period later: 1 / (rate (1 + ppm(T))) in true time.
      const double dT = truth.die_temp_degC - 25.0;
      const double ppm =
          dev.crystal_ppm + dev.crystal_tempco_ppm_per_degC * dT + dev.crystal_cubic_ppm_per_degC3 * dT * dT * dT;
      t_local_s += 1.0 / (rate_hz * (1.0 + ppm * 1e-6));
      // USB to the server, which reads in order; then UDP to the client, in order.
      t_server_s =
          after_stall(std::max(t_server_s, t_true + rng.uniform(tp->usb_latency_min_s, tp->usb_latency_max_s)));
      const double burst = dev.server == 0 ? 0.0 : burst_extra(t_server_s);
      const double net = dev.server == 0 ? tp->loopback_delay_s + rng.exponential(tp->loopback_delay_s / 2.0)
                                         : tp->ethernet_delay_s + rng.exponential(tp->ethernet_jitter_mean_s) + burst;
      t_client_s = std::max(t_client_s, t_server_s + net);
      const bool is_lost = rng.chance(tp->loss_probability) || (burst > 0.0 && rng.chance(tp->burst_loss_probability));
      ++k;
      ++sent;
      if (is_lost) {
        ++lost;
        continue;
      }
      row.frame.serial = dev.serial;
      for (size_t i = 0; i < 3; ++i) {
        row.frame.accel_raw[i] = raw.accel_raw[i];
        row.frame.gyro_raw[i] = raw.gyro_raw[i];
      }
      row.frame.temp_raw = raw.temp_raw;
      row.frame.device_us = static_cast<uint32_t>(counter & 0xFFFFFFFFu);
      const double server_s = t_server_s * (1.0 + clock.drift_ppm * 1e-6) + clock.offset_s;
      row.send_time_us = epoch_us + std::llround(server_s * 1e6);
      row.recv_time_us = epoch_us + std::llround(t_client_s * 1e6);
      return has_row = true;
    }
  }
};

RecordingGenerator::RecordingGenerator(const SimParams& params, const Hardware& hw, UnitMotionSource& source,
                                       uint64_t seed, double t0_s, double duration_s, int64_t epoch_us) {
  const auto session_seed = stream_seed(seed, static_cast<uint64_t>(std::llround(t0_s * 1000.0)));
  // Congestion bursts on the boom's switch delay every Ethernet unit alike.
  bursts_ = std::make_shared<std::vector<Burst>>(draw_bursts(params.timing, session_seed, t0_s + duration_s));
  stalls_ =
      std::make_shared<std::array<std::vector<Burst>, 3>>(draw_stalls(params.timing, session_seed, t0_s + duration_s));
  std::vector<UnitDevice> devices(hw.units.begin(), hw.units.end());
  devices.insert(devices.end(), hw.spares.begin(), hw.spares.end());
  for (const auto& dev : devices) {
    auto* s = new Stream(params.timing, dev, hw.servers[static_cast<size_t>(dev.server)], source, session_seed);
    s->rate_hz = params.timing.sample_rate_hz;
    s->t_local_s = dev.phase_s;
    s->device0_s = (t0_s + dev.phase_s) * (1.0 + dev.crystal_ppm * 1e-6);
    s->t0_s = t0_s;
    s->t_end_s = t0_s + duration_s;
    s->epoch_us = epoch_us - std::llround(t0_s * 1e6);  // UTC of true time 0
    s->bursts = dev.server != 0 ? bursts_.get() : nullptr;
    s->stalls = &(*stalls_)[static_cast<size_t>(dev.server)];
    s->advance();
    streams_.push_back(s);
  }
}

RecordingGenerator::~RecordingGenerator() {
  for (auto* s : streams_) delete s;
}

bool RecordingGenerator::next(protocol::RecordingRow& row) {
  Stream* best = nullptr;
  for (auto* s : streams_) {
    if (s->has_row && (best == nullptr || s->row.recv_time_us < best->row.recv_time_us)) best = s;
  }
  if (best == nullptr) return false;
  row = best->row;
  best->advance();
  return true;
}

uint64_t RecordingGenerator::frames_sent() const {
  uint64_t n = 0;
  for (auto* s : streams_) n += s->sent;
  return n;
}
uint64_t RecordingGenerator::frames_lost() const {
  uint64_t n = 0;
  for (auto* s : streams_) n += s->lost;
  return n;
}

LiveFrames::LiveFrames(const SimParams& params, const Hardware& hw, UnitMotionSource& source, uint64_t seed)
    : timing_(&params.timing), source_(&source) {
  for (const auto& dev : hw.units) {
    const auto u = static_cast<uint64_t>(dev.unit);
    units_.push_back(Unit{dev, Mpu6050Model(dev.errors, stream_seed(seed, kStreamFrames + 2 * u)),
                          Rng(stream_seed(seed, kStreamFrames + 2 * u + 1)),
                          1.0 / (params.timing.sample_rate_hz * (1.0 + dev.crystal_ppm * 1e-6)), 0});
  }
}

LiveFrames::Item LiveFrames::next() {
  Unit* best = nullptr;
  double best_t = 0.0;
  for (auto& u : units_) {
    const double t = u.dev.phase_s + static_cast<double>(u.k) * u.period_s;
    if (best == nullptr || t < best_t) {
      best = &u;
      best_t = t;
    }
  }
  Unit& u = *best;
  const RawImuSample raw = u.mpu.measure(source_->sample(u.dev.unit, best_t));
  Item item;
  item.t_s = best_t;
  item.unit = u.dev.unit;
  item.frame.serial = u.dev.serial;
  for (size_t i = 0; i < 3; ++i) {
    item.frame.accel_raw[i] = raw.accel_raw[i];
    item.frame.gyro_raw[i] = raw.gyro_raw[i];
  }
  item.frame.temp_raw = raw.temp_raw;
  const auto jitter_us = static_cast<uint64_t>(u.rng.uniform(0.0, timing_->poll_jitter_us));
  const uint64_t counter = static_cast<uint64_t>(u.dev.counter0_us) +
                           static_cast<uint64_t>(std::llround(best_t * 1e6 * (1.0 + u.dev.crystal_ppm * 1e-6))) +
                           jitter_us;
  item.frame.device_us = static_cast<uint32_t>(counter & 0xFFFFFFFFu);
  ++u.k;
  return item;
}

std::string format_ecu_candump(int64_t t_us, double q1_rad, double q2_rad, double q3_rad, double q4_m) {
  return fmt::format("({}) can0 {}\n", epoch_text(t_us), ecu_frame_text(q1_rad, q2_rad, q3_rad, q4_m));
}

SessionSummary run_session(const SimParams& params, const crane::CraneConfig& crane, const SessionOptions& o) {
  prepare_dir(o.out_dir);
  SessionSummary sum;
  const crane::Kinematics kin(crane.geometry);
  Programme prog = build_programme(o.kind, params, kin, o.seed, o.duration_s);
  const double duration = prog.duration_s;
  Scene scene(kin, params, prog, o.seed);
  const Hardware hw = draw_hardware(params, crane, o.seed);
  const auto epoch_us = static_cast<int64_t>(std::llround(params.session.start_epoch_s * 1e6));
  const std::string header = fmt::format("# boomsense sim: programme {}, seed {}, {:.3f} s\n# {}\n", prog.name, o.seed,
                                         duration, o.command_line);

  // Recording.
  {
    RecordingGenerator gen(params, hw, scene, o.seed, 0.0, duration, epoch_us);
    sum.frames = write_recording(o.out_dir / "recording.tsv", gen, header, sum.files);
    sum.lost = gen.frames_lost();
  }
  // Truth: joint states at 1 kHz on the client clock.
  {
    const auto path = o.out_dir / "truth.csv";
    File f = create_new(path, sum.files);
    put(f.get(), "time_s,q1_rad,q2_rad,q3_rad,q4_m,q5_rad,sway_x_rad,sway_y_rad,chassis_roll_rad,chassis_pitch_rad\n");
    const auto n = static_cast<int64_t>(std::floor(duration * 1000.0));
    for (int64_t j = 0; j <= n; ++j) {
      const double t = static_cast<double>(j) * 1e-3;
      const auto q = scene.joints(t);
      const auto tilt = scene.chassis_tilt(q);
      put(f.get(), fmt::format("{},{:.7f},{:.7f},{:.7f},{:.6f},{:.7f},{:.7f},{:.7f},{:.7f},{:.7f}\n",
                               epoch_text(epoch_us + j * 1000), q.q1_rad, q.q2_rad, q.q3_rad, q.q4_m, q.q5_rad,
                               q.sway_x_rad, q.sway_y_rad, tilt[0], tilt[1]));
    }
    finish(f, path);
  }
  // CAN: the ECU's measurement at ~100 Hz and the other devices' traffic.
  write_can_log(o.out_dir / "can.log", scene, params, stream_seed(o.seed, kStreamCan), duration, epoch_us, sum.files);
  // What an installer without an ECU measures: a level at some rests.
  write_level_readings(o.out_dir / "levels.csv", scene, kin, params.dataset, params.dataset.level_rests,
                       stream_seed(o.seed, kStreamLevels), duration, epoch_us, sum.files);
  // Impacts: truth, and the laser-scanner-like reference.
  {
    const auto path = o.out_dir / "impacts_truth.csv";
    File f = create_new(path, sum.files);
    put(f.get(),
        "time_s,kind,span,position,arc_m,peak_mps2,dir_x,dir_y,dir_z,arrival1_s,arrival2_s,arrival3_s,arrival4_s,"
        "arrival5_s,arrival6_s,moving,q4_m,contact_s\n");
    for (const auto& it : scene.impacts()) {
      std::string arrivals;
      for (const auto& a : it.arrival) arrivals += "," + epoch_text(epoch_us + std::llround(a.arrival_s * 1e6));
      arrivals += fmt::format(",{},{:.4f},{:.4f}", it.moving ? 1 : 0, it.q4_m, it.impact.contact_s);
      put(f.get(), fmt::format("{},{},{},{:.4f},{:.4f},{:.3f},{:.4f},{:.4f},{:.4f}{}\n",
                               epoch_text(epoch_us + std::llround(it.impact.t_s * 1e6)), it.impact.kind, it.span,
                               it.position, it.impact.arc_m, it.impact.peak_mps2, it.impact.direction_base[0],
                               it.impact.direction_base[1], it.impact.direction_base[2], arrivals));
    }
    finish(f, path);
  }
  {
    const auto path = o.out_dir / "impacts_reference.csv";
    File f = create_new(path, sum.files);
    put(f.get(), "time_s,span,position\n");
    Rng rng(stream_seed(o.seed, kStreamReference));
    const auto& rp = params.reference;
    const double scan_phase = rng.uniform(0.0, 1.0 / rp.scan_rate_hz);
    for (const auto& it : scene.impacts()) {
      const double noise_m = rng.normal(0.0, rp.position_noise_m);
      const double jitter = rng.normal(0.0, rp.time_jitter_s);
      // Stick-slip, valve knocks and chassis knocks are not scanner events.
      if (it.impact.kind == "drag" || it.impact.kind == "valve-slam" || it.impact.kind == "chassis-knock") continue;
      // The scanner sees the striker in the first scan after contact.
      const double t_scan = scan_phase + std::ceil((it.impact.t_s - scan_phase) * rp.scan_rate_hz) / rp.scan_rate_hz;
      const auto arcs = scene.true_unit_arcs(scene.joint_tracks(it.impact.t_s));
      const double s0 = arcs[static_cast<size_t>(it.span - 1)], s1 = arcs[static_cast<size_t>(it.span)];
      const double pos = s1 > s0 ? std::clamp(it.position + noise_m / (s1 - s0), 0.0, 1.0) : it.position;
      put(f.get(),
          fmt::format("{},{},{:.3f}\n", epoch_text(epoch_us + std::llround((t_scan + jitter) * 1e6)), it.span, pos));
    }
    finish(f, path);
    sum.impacts = scene.impacts().size();
  }
  {
    const auto path = o.out_dir / "labels.csv";
    File f = create_new(path, sum.files);
    put(f.get(), "time_s,motion\n");
    for (const auto& [t, what] : prog.labels) {
      if (t < duration) put(f.get(), fmt::format("{},{}\n", epoch_text(epoch_us + std::llround(t * 1e6)), what));
    }
    finish(f, path);
  }
  std::array<ThermalModel, 6> thermal;
  for (int u = 1; u <= 6; ++u) thermal[static_cast<size_t>(u - 1)] = scene.thermal(u);
  write_units_json(o.out_dir / "units.json", hw, o, &thermal, scene.instance(), sum.files);
  sum.duration_s = duration;
  return sum;
}

namespace {
// Pose k's orientation R_world_unit: the six faces up, then tilted ones.
Eigen::Matrix3d pose_rotation(int k, Rng& rng) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  switch (k) {
    case 0: return Eigen::Matrix3d::Identity();                                 // z up
    case 1: return AngleAxisd(kPi, Vector3d::UnitX()).toRotationMatrix();       // z down
    case 2: return AngleAxisd(-kPi / 2, Vector3d::UnitY()).toRotationMatrix();  // x up
    case 3: return AngleAxisd(kPi / 2, Vector3d::UnitY()).toRotationMatrix();   // x down
    case 4: return AngleAxisd(kPi / 2, Vector3d::UnitX()).toRotationMatrix();   // y up
    case 5: return AngleAxisd(-kPi / 2, Vector3d::UnitX()).toRotationMatrix();  // y down
    case 6: return (AngleAxisd(kPi / 4, Vector3d::UnitX()) * AngleAxisd(kPi / 5, Vector3d::UnitY())).toRotationMatrix();
    case 7:
      return (AngleAxisd(-3 * kPi / 4, Vector3d::UnitY()) * AngleAxisd(kPi / 3, Vector3d::UnitX())).toRotationMatrix();
    default: {
      Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
      return q.normalized().toRotationMatrix();
    }
  }
}
}  // namespace

SessionSummary run_calibration(const SimParams& params, const crane::CraneConfig& crane, const SessionOptions& o) {
  prepare_dir(o.out_dir);
  SessionSummary sum;
  const Hardware hw = draw_hardware(params, crane, o.seed);
  const auto& cp = params.calibration;
  const double pose_s = o.duration_s > 0 ? o.duration_s : cp.pose_duration_s;
  const int poses = cp.poses;
  Rng rng(stream_seed(o.seed, kStreamCalib));
  const auto epoch0_us = static_cast<int64_t>(std::llround(params.session.start_epoch_s * 1e6));
  for (int k = 0; k < poses; ++k) {
    const Eigen::Matrix3d R_pose = pose_rotation(k, rng);
    std::array<Eigen::Matrix3d, 6> R;
    std::array<ThermalModel, 6> thermal;
    for (size_t u = 0; u < 6; ++u) {
      // Each unit sits a little askew in the vise (up to ~2 deg).
      const Eigen::Vector3d tilt(rng.normal(0.0, 0.02), rng.normal(0.0, 0.02), rng.normal(0.0, 0.02));
      R[u] = R_pose * Eigen::AngleAxisd(tilt.norm(), tilt.normalized()).toRotationMatrix();
      // Cold start, heated towards end + 10 degC so end_temp is reached near the end.
      ThermalModel& t = thermal[u];
      t.start_degC = cp.start_temp_degC + rng.uniform(-cp.start_spread_degC, cp.start_spread_degC);
      t.settle_degC = cp.end_temp_degC + 10.0;
      const double ratio = (t.start_degC - t.settle_degC) / (cp.end_temp_degC - t.settle_degC);
      t.time_constant_s = pose_s / std::log(ratio) * rng.uniform(0.85, 1.15);
    }
    StillSource source(R, thermal, params.session.gravity_mps2);
    // Poses follow each other with a minute to re-clamp; the units stay powered.
    const double t0 = static_cast<double>(k) * (pose_s + 60.0);
    RecordingGenerator gen(params, hw, source, o.seed, t0, pose_s, epoch0_us + std::llround(t0 * 1e6));
    const std::string header = fmt::format(
        "# boomsense sim: calibration pose {} of {}, seed {}, {:.3f} s, gravity in world z; R_world_pose row-major "
        "{:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f}\n# {}\n",
        k + 1, poses, o.seed, pose_s, R_pose(0, 0), R_pose(0, 1), R_pose(0, 2), R_pose(1, 0), R_pose(1, 1),
        R_pose(1, 2), R_pose(2, 0), R_pose(2, 1), R_pose(2, 2), o.command_line);
    sum.frames += write_recording(o.out_dir / fmt::format("calib_pose{:02d}.tsv", k + 1), gen, header, sum.files);
    sum.lost += gen.frames_lost();
  }
  write_units_json(o.out_dir / "units.json", hw, o, nullptr,
                   draw_crane_instance(params, params.session.hardware_seed), sum.files);
  sum.duration_s = pose_s * poses;
  return sum;
}

}  // namespace boomsense::sim
