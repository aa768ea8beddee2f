#include "boomsense/sim/params.hpp"

#include "boomsense/protocol/files.hpp"

#include <cmath>
#include <limits>
#include <span>
#include <variant>

#include <fmt/format.h>
#include <toml++/toml.h>

namespace boomsense::sim {
namespace {

using Target = std::variant<double*, int*, uint64_t*, bool*, std::string*, std::span<double>, Range*>;

// What values a parameter takes: every number of it (each end of a range,
// each element of an array) within [lo, hi], an open end excluded. Checked
// where the file sets it (FILE:LINE), and for every default by the tests.
struct Limits {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  bool holds(double v) const { return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi); }
  bool unbounded() const { return std::isinf(lo) && std::isinf(hi); }
  std::string text() const {
    if (unbounded()) return "";
    if (std::isinf(hi)) return fmt::format("{} {}", lo_open ? ">" : ">=", lo);
    if (std::isinf(lo)) return fmt::format("{} {}", hi_open ? "<" : "<=", hi);
    return fmt::format("{}{}, {}{}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]");
  }
};
constexpr Limits kAny{};
constexpr Limits kPositive{0.0, std::numeric_limits<double>::infinity(), true, false};
constexpr Limits kNonNegative{0.0, std::numeric_limits<double>::infinity(), false, false};
constexpr Limits kRatio{0.0, 1.0, true, true};        // a damping ratio: (0, 1)
constexpr Limits kProbability{0.0, 1.0, false, true};  // [0, 1)
constexpr Limits kShare{0.0, 1.0, false, false};       // [0, 1]
constexpr Limits within(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Limits at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }

struct Binding {
  const char* section;
  const char* key;
  const char* unit;
  const char* reason;
  Target target;
  Limits limits = kAny;
};

std::vector<Binding> bindings(SimParams& p) {
  auto& s = p.session;
  auto& m = p.motion;
  auto& t = p.tool;
  auto& c = p.chassis;
  auto& i = p.imu;
  auto& h = p.thermal;
  auto& tm = p.timing;
  auto& mo = p.mounting;
  auto& de = p.deflection;
  auto& hy = p.hydraulics;
  auto& w = p.waves;
  auto& im = p.impacts;
  auto& en = p.engine;
  auto& ba = p.bait;
  auto& r = p.reference;
  auto& cn = p.can;
  auto& cb = p.calibration;
  auto& ds = p.dataset;
  return {
      {"", "crane_config", "path", "crane TOML (INTERFACES section 4), relative to this file's folder",
       &p.crane_config},
      {"session", "start_epoch_s", "s", "client UTC at true time 0; the INTERFACES section 3 example's epoch",
       &s.start_epoch_s},
      {"session", "gravity_mps2", "m/s^2",
       "INTERFACES section 1 fixes g = 9.81 for the scales; the thesis assumed it too (3.4.1)", &s.gravity_mps2},
      {"session", "hardware_seed", "1",
       "the crane instance (units' IMU errors and crystals, their mounting, the boom's stiffness and masses, "
       "hydraulics, wave paths, ECU errors) is drawn from this seed, not from --seed: the same crane in every session, "
       "as in the field",
       &s.hardware_seed},
      {"motion", "initial", "deg,deg,deg,m,deg",
       "q1..q5 at start of the still programme and of the thesis-order motion list before the per-seed draw",
       std::span<double>(m.initial)},
      {"motion", "slow_slew_degps", "deg/s", "slow slew of the thesis' motion session (3.4.2); typical forestry crane",
       &m.slow_slew_degps},
      {"motion", "fast_slew_degps", "deg/s", "fast slew; forestry cranes slew at up to about 40 deg/s",
       &m.fast_slew_degps},
      {"motion", "lift_degps", "deg/s", "hydraulic lift cylinder, assumed", &m.lift_degps},
      {"motion", "transfer_degps", "deg/s", "hydraulic transfer cylinder, assumed", &m.transfer_degps},
      {"motion", "extension_mps", "m/s", "telescope speed, assumed", &m.extension_mps},
      {"motion", "rotator_degps", "deg/s", "tool rotator, assumed", &m.rotator_degps},
      {"motion", "pause_s", "s", "pause before the first motion (thesis 4.3.2: short intervals of no control input)",
       &m.pause_s},
      {"motion", "q2_min_deg", "deg", "lift range of the drawn poses and moves", &m.q2_min_deg},
      {"motion", "q2_max_deg", "deg", "lift range of the drawn poses and moves", &m.q2_max_deg},
      {"motion", "q3_min_deg", "deg", "transfer range of the drawn poses and moves", &m.q3_min_deg},
      {"motion", "q3_max_deg", "deg", "transfer range of the drawn poses and moves", &m.q3_max_deg},
      {"motion", "q4_min_m", "m", "d4 range (whole distance, INTERFACES section 3)", &m.q4_min_m},
      {"motion", "q4_max_m", "m", "d4 range", &m.q4_max_m},
      {"motion", "amplitude_scale", "1",
       "per seed and motion: amplitude of an elemental motion times a draw from this range (an operator never repeats "
       "a move exactly)",
       &m.amplitude_scale},
      {"motion", "rate_scale", "1", "per seed and motion: lever rate times a draw from this range", &m.rate_scale},
      {"motion", "ramp_range_s", "s",
       "per motion: raised-cosine velocity ramps of smooth lever movements drawn from this range", &m.ramp_range_s},
      {"motion", "pause_range_s", "s", "pauses between motions (issue 12: a real drive rests for 2 to 4 s)",
       &m.pause_range_s},
      {"motion", "pause_share", "1", "share of motions followed by a pause; the others run straight into the next",
       &m.pause_share, kShare},
      {"motion", "constant_slew_degps", "deg/s",
       "rates of the constant-rate slews of a drive (above the 5.7 deg/s of crane_eval's slew phases, below the ~40 "
       "deg/s of a forestry crane)",
       &m.constant_slew_degps},
      {"motion", "constant_slew_deg", "deg", "lengths of the constant-rate slews", &m.constant_slew_deg},
      {"motion", "abrupt_ramp_range_s", "s",
       "ramps of sudden lever changes (valve slams, abrupt stops); they excite sway and the joints' hydraulic ringing",
       &m.abrupt_ramp_range_s},
      {"motion", "joint_step_scale", "1",
       "a drive's lift, transfer and combined moves are this many times their nominal 10, 18, 8 and 15 deg",
       &m.joint_step_scale},
      {"tool", "pendulum_length_m", "m",
       "equivalent length of the tool as a physical pendulum (pole longer than the 0.8 m to unit 1); ~0.5 Hz sway",
       &t.pendulum_length_m, kPositive},
      {"tool", "sway_damping_ratio", "1", "free pivot with friction; sway visibly rings for tens of seconds",
       &t.sway_damping_ratio},
      {"chassis", "roll0_deg", "deg", "ground not level; gives unit 6 a non-trivial gravity direction", &c.roll0_deg},
      {"chassis", "pitch0_deg", "deg", "ground not level", &c.pitch0_deg},
      {"chassis", "tilt_per_reach_deg_per_m", "deg/m",
       "quasi-static sway of the tractor on its tyres per metre of horizontal tip reach (thesis 3.1: no outriggers, "
       "the chassis sways on suspension and tyres), assumed",
       &c.tilt_per_reach_deg_per_m},
      {"imu", "accel_noise_mps2", "m/s^2",
       "MPU-6050 datasheet: 400 ug/sqrt(Hz) over the 184 Hz DLPF (noise bandwidth of a 2nd-order Butterworth 1.11 x "
       "184 Hz): 0.056 m/s^2 rms",
       &i.accel_noise_mps2},
      {"imu", "gyro_noise_degps", "deg/s",
       "MPU-6050 datasheet: 0.005 deg/s/sqrt(Hz) over 1.11 x 188 Hz: 0.072 deg/s rms", &i.gyro_noise_degps},
      {"imu", "temp_noise_degC", "degC", "temperature sensor noise, assumed (raw step is 1/340 degC)",
       &i.temp_noise_degC},
      {"imu", "gain_sigma", "1", "per-axis scale error; datasheet tolerance +-3 % (3 sigma)", &i.gain_sigma},
      {"imu", "cross_axis_sigma", "1", "cross-axis sensitivity; datasheet +-2 %", &i.cross_axis_sigma},
      {"imu", "reference_temp_degC", "degC", "temperature at which a bias equals its constant term",
       &i.reference_temp_degC},
      {"imu", "accel_bias_sigma_mps2", "m/s^2", "zero-g offset at 25 degC; datasheet +-50 mg (x, y), +-80 mg (z)",
       &i.accel_bias_sigma_mps2},
      {"imu", "accel_turn_on_sigma_mps2", "m/s^2",
       "each power-on's own zero-g shift per axis, drawn per session and unit on top of the unit's bias (its "
       "repeatability: the MPU-6050 datasheet gives none; crane-dev's units at one attitude and temperature read "
       "gravity's magnitude 10-30 mm/s^2 apart between sessions, bench/crane_dev/session_bias.py); 0: the same bias at "
       "every power-on",
       &i.accel_turn_on_sigma_mps2, kNonNegative},
      {"imu", "accel_bias_slope_max_mps2_per_degC", "m/s^2/degC",
       "zero-g change with temperature (datasheet +-35 mg over -40..85 degC is typical; issue 3 and thesis Fig. 7 show "
       "up to ~2 m/s^2 over -25..+50)",
       &i.accel_bias_slope_max_mps2_per_degC},
      {"imu", "accel_bias_curvature_max_mps2_per_degC2", "m/s^2/degC^2",
       "bias curves are smooth but not straight (thesis 4.1: piecewise-linear fit needed)",
       &i.accel_bias_curvature_max_mps2_per_degC2},
      {"imu", "accel_bias_cubic_max_mps2_per_degC3", "m/s^2/degC^3",
       "cubic term: the curve bends differently below and above room temperature (thesis Fig. 7); up to ~0.13 m/s^2 at "
       "40 degC from T_ref",
       &i.accel_bias_cubic_max_mps2_per_degC3},
      {"imu", "gyro_bias_sigma_degps", "deg/s",
       "zero-rate output; datasheet +-20 deg/s untrimmed, ~1 deg/s after factory trim is usual",
       &i.gyro_bias_sigma_degps},
      {"imu", "gyro_bias_slope_max_degps_per_degC", "deg/s/degC",
       "ZRO variation; datasheet +-20 deg/s over -40..85 degC; thesis cites up to 5 deg/s over -25..70",
       &i.gyro_bias_slope_max_degps_per_degC},
      {"imu", "gyro_bias_curvature_max_degps_per_degC2", "deg/s/degC^2", "smooth, not straight",
       &i.gyro_bias_curvature_max_degps_per_degC2},
      {"imu", "gyro_bias_cubic_max_degps_per_degC3", "deg/s/degC^3", "cubic term, as for the accelerometer",
       &i.gyro_bias_cubic_max_degps_per_degC3},
      {"imu", "accel_gain_tempco_max_per_degC", "1/degC",
       "accelerometer sensitivity change vs temperature, datasheet +-0.02 %/degC; uniform per axis in +-max",
       &i.accel_gain_tempco_max_per_degC},
      {"imu", "gyro_gain_tempco_max_per_degC", "1/degC",
       "gyroscope sensitivity variation over temperature, datasheet +-2 % over -40..85 degC",
       &i.gyro_gain_tempco_max_per_degC},
      {"imu", "gyro_g_sensitivity_degps_per_g", "deg/s/g",
       "gyroscope linear acceleration sensitivity, datasheet 0.1 deg/s/g; each matrix entry uniform in +-value",
       &i.gyro_g_sensitivity_degps_per_g},
      {"imu", "accel_nonlinearity", "1",
       "datasheet: 0.5 % of full scale (best-fit straight line); a cubic per axis reaching +-value x FS at full scale",
       &i.accel_nonlinearity},
      {"imu", "gyro_nonlinearity", "1", "datasheet: 0.2 % of full scale", &i.gyro_nonlinearity},
      {"imu", "dlpf_accel_hz", "Hz",
       "DLPF_CFG 1 as the firmware sets it (firmware/core mpu6050.hpp; register map 4.3: accel 184 Hz); a 2nd-order "
       "Butterworth at this corner; 0 = off",
       &i.dlpf_accel_hz},
      {"imu", "dlpf_gyro_hz", "Hz", "DLPF_CFG 1: gyro 188 Hz; 0 = off", &i.dlpf_gyro_hz},
      {"thermal", "ambient_degC", "degC", "thesis 3.1: ambient 20..30 degC during the experiments", &h.ambient_degC},
      {"thermal", "self_heating_min_degC", "degC",
       "die above ambient in the sealed enclosure (Teensy + regulator), assumed; units differ",
       &h.self_heating_min_degC},
      {"thermal", "self_heating_max_degC", "degC", "see self_heating_min_degC", &h.self_heating_max_degC},
      {"thermal", "time_constant_min_s", "s",
       "first-order thermal time constant of an aluminium enclosure, assumed; units differ", &h.time_constant_min_s, kPositive},
      {"thermal", "time_constant_max_s", "s", "see time_constant_min_s", &h.time_constant_max_s},
      {"timing", "sample_rate_hz", "Hz", "1 kHz per unit (thesis 3.3.1; INTERFACES section 5)", &tm.sample_rate_hz, kPositive},
      {"timing", "crystal_ppm_max", "ppm",
       "Teensy 3.2 16 MHz crystal at 25 degC: tens of ppm (issue 3); uniform in +-max", &tm.crystal_ppm_max},
      {"timing", "crystal_tempco_max_ppm_per_degC", "ppm/degC",
       "AT-cut crystal: linear term of its cubic frequency-temperature curve set by the cut angle (Vig, Quartz Crystal "
       "Resonators and Oscillators tutorial); uniform in +-max; the die temperature stands for the crystal's",
       &tm.crystal_tempco_max_ppm_per_degC},
      {"timing", "crystal_cubic_ppm_per_degC3", "ppm/degC^3",
       "AT-cut crystal: cubic term about 25 degC (about 1e-4 ppm/K^3 for the AT cut)", &tm.crystal_cubic_ppm_per_degC3},
      {"timing", "poll_jitter_us", "us",
       "latency between sample and reading the counter in the poll loop (I2C read of 14 bytes at 400 kHz takes ~350 "
       "us, jitter much less)",
       &tm.poll_jitter_us},
      {"timing", "usb_latency_min_s", "s", "USB full-speed serial: 1 ms frames, so 0.1..1.1 ms to the host's read",
       &tm.usb_latency_min_s},
      {"timing", "usb_latency_max_s", "s", "see usb_latency_min_s", &tm.usb_latency_max_s},
      {"timing", "mini_pc_clock_offset_max_s", "s",
       "mini PCs 1 (units 1-2) and 2 (units 3-4): NTP leaves them milliseconds off (thesis 3.3.5)",
       &tm.mini_pc_clock_offset_max_s},
      {"timing", "mini_pc_clock_drift_ppm_max", "ppm", "residual drift of an NTP-disciplined clock, assumed",
       &tm.mini_pc_clock_drift_ppm_max},
      {"timing", "ethernet_delay_s", "s", "two switch hops on 100 Mbit/s Ethernet plus the stacks, assumed",
       &tm.ethernet_delay_s},
      {"timing", "ethernet_jitter_mean_s", "s", "exponential extra delay (thesis 3.3.5: not time-deterministic)",
       &tm.ethernet_jitter_mean_s},
      {"timing", "burst_rate_per_s", "1/s", "rate of congestion bursts on the boom's switch (Poisson), assumed",
       &tm.burst_rate_per_s},
      {"timing", "burst_duration_s", "s", "length of a burst", &tm.burst_duration_s, kPositive},
      {"timing", "burst_extra_delay_max_s", "s", "queueing delay at a burst's start, draining linearly",
       &tm.burst_extra_delay_max_s},
      {"timing", "burst_loss_probability", "1", "per frame during a burst: the client's socket buffer overflows",
       &tm.burst_loss_probability, kProbability},
      {"timing", "stall_rate_per_s", "1/s",
       "a server (mini PC or cabin computer) stops reading its USB ports for a while (scheduling, USB hub), Poisson; "
       "assumed",
       &tm.stall_rate_per_s},
      {"timing", "stall_s", "s", "length of a stall; the frames wait in the serial buffers and then arrive in a rush",
       &tm.stall_s},
      {"timing", "loopback_delay_s", "s", "units 5-6: server and client on the cabin computer (loopback UDP)",
       &tm.loopback_delay_s},
      {"timing", "loss_probability", "1", "occasional lost frames (checksum errors, UDP drops), per frame",
       &tm.loss_probability, kProbability},
      {"timing", "random_power_on", "flag",
       "true: each unit's 32-bit us counter starts anywhere (it wraps after 71.6 min); false: at 0", &tm.random_power_on},
      {"mounting", "enabled", "flag", "true: each unit's clamp is rotated and offset against Table 2", &mo.enabled},
      {"mounting", "misalignment_sigma_deg", "deg",
       "per axis (x, y, z of the unit): packages clamped by hand to welded profiles are not square, a few degrees "
       "(issue 12); normal, clipped at misalignment_max_deg",
       &mo.misalignment_sigma_deg},
      {"mounting", "misalignment_max_deg", "deg", "see misalignment_sigma_deg", &mo.misalignment_max_deg},
      {"mounting", "position_sigma_m", "m",
       "per axis: where the clamp sits against the Table 2 point, assumed (a tape measure on a boom)",
       &mo.position_sigma_m},
      {"deflection", "enabled", "flag",
       "true: the booms bend under their own weight and the tool's (Euler-Bernoulli cantilevers), the column tilts",
       &de.enabled},
      {"deflection", "inner_mass_kg_per_m", "kg/m",
       "inner (lift) boom: steel box ~200x200x8 mm is 48 kg/m, plus cylinders and hoses", &de.inner_mass_kg_per_m},
      {"deflection", "outer_mass_kg_per_m", "kg/m",
       "outer boom with the extension inside: box ~150x150x8 mm is 36 kg/m, nested, with hoses",
       &de.outer_mass_kg_per_m},
      {"deflection", "inner_ei_nm2", "N m^2",
       "bending stiffness E I of the inner boom: E = 210 GPa, I of a 200x200x8 mm box 3.8e-5 m^4 gives 7.9e6",
       &de.inner_ei_nm2, kPositive},
      {"deflection", "outer_ei_nm2", "N m^2",
       "outer boom and extension: a 150x150x8 mm box gives 3.2e6, the telescope's overlap less", &de.outer_ei_nm2, kPositive},
      {"deflection", "tool_mass_kg", "kg",
       "tool at the tip: thesis 3.1, a passive steel weight at the end of a one metre pole, with rotator and link",
       &de.tool_mass_kg},
      {"deflection", "column_stiffness_nm_per_rad", "N m/rad",
       "rotational stiffness of the slew column's foot (slew bearing, its bolts and the crane frame), assumed",
       &de.column_stiffness_nm_per_rad, kPositive},
      {"deflection", "telescope_play_deg", "deg",
       "the extension slides on wear pads with clearance (about 0.5-1 mm over a ~0.4 m overlap); gravity takes up the "
       "play",
       &de.telescope_play_deg},
      {"deflection", "telescope_play_moment_nm", "N m",
       "bending moment at the housing at which the play is half taken up (tanh), assumed",
       &de.telescope_play_moment_nm, kPositive},
      {"hydraulics", "enabled", "flag",
       "true: joints follow the commanded trajectory through a lightly damped second-order response", &hy.enabled},
      {"hydraulics", "slew_frequency_hz", "Hz",
       "hydraulic natural frequency w_h = sqrt(4 beta A^2 / (V m)) (Merritt, Hydraulic Control Systems, 1967, ch. 6); "
       "the slew drives the largest inertia, so lowest",
       &hy.slew_frequency_hz, kPositive},
      {"hydraulics", "lift_frequency_hz", "Hz",
       "lift cylinder, see slew_frequency_hz; a few Hz for a boom of this size", &hy.lift_frequency_hz, kPositive},
      {"hydraulics", "transfer_frequency_hz", "Hz", "transfer cylinder (smaller inertia than lift)",
       &hy.transfer_frequency_hz, kPositive},
      {"hydraulics", "extension_frequency_hz", "Hz", "telescope cylinder", &hy.extension_frequency_hz, kPositive},
      {"hydraulics", "damping_ratio", "1",
       "valve-controlled actuators are lightly damped, zeta ~0.05..0.2 (Merritt); per joint", &hy.damping_ratio, kRatio},
      {"waves", "flexural_kappa_m_per_sqrt_s", "m/s^0.5",
       "(E I / rho A)^(1/4) of the booms: flexural phase speed c = kappa sqrt(w), group speed 2c (Euler-Bernoulli; "
       "Cremer, Heckl, Petersson: Structure-Borne Sound); 150-200 mm steel boxes with hoses give 13..18",
       &w.flexural_kappa_m_per_sqrt_s, kPositive},
      {"waves", "band_hz", "Hz", "band of the synthesised wave components (log-spaced), below the 500 Hz Nyquist rate",
       &w.band_hz, kPositive},
      {"waves", "components", "count",
       "wave components per strike and unit (each a causal damped sine arriving at its own group delay)",
       &w.components, within(1, 64)},
      {"waves", "attenuation_length_m", "m",
       "amplitude falls by e per this distance along the centre line (radiation into hoses, friction), per crane",
       &w.attenuation_length_m, kPositive},
      {"waves", "joint_transmission", "1",
       "share of the amplitude passed by each pinned joint, the telescope's pads, the tool's pivot and the slew "
       "bearing (impedance change at a junction, Cremer-Heckl ch. 6), per crane and joint",
       &w.joint_transmission},
      {"waves", "telescope_housing_m", "m",
       "the extension leaves the outer boom's housing this far from its root (where the pads are), assumed",
       &w.telescope_housing_m},
      {"waves", "loss_factor", "1",
       "structural loss factor eta of a bolted, pinned steel boom (Cremer-Heckl: built-up structures 0.01..0.1); a "
       "component at f rings with decay rate pi f eta",
       &w.loss_factor, kPositive},
      {"waves", "max_ring_s", "s",
       "longest decay time of a component (thesis 4.4.1: most vibration is over within the 0.27 s window)",
       &w.max_ring_s, kPositive},
      {"waves", "mount_frequency_hz", "Hz",
       "resonance of each unit's package on its clamp, per crane and unit (an enclosure on a bracket: tens to hundreds "
       "of Hz), assumed",
       &w.mount_frequency_hz, kPositive},
      {"waves", "mount_damping_ratio", "1", "damping of that resonance (rubber-free metal clamp: a few per cent)",
       &w.mount_damping_ratio, kRatio},
      {"waves", "unit_gain", "1",
       "per unit 1..6: coupling of the package to the boom; unit 5 sits on the damped laser-scanner mount (thesis "
       "4.4.1, 62.5 % threshold); unit 6 on the chassis",
       std::span<double>(w.unit_gain)},
      {"waves", "contact_time_s", "s",
       "contact time of a strike (hammer or log on steel: 1..4 ms); the half-sine force pulse's spectrum sets the high "
       "frequencies",
       &w.contact_time_s, kPositive},
      {"waves", "source_spectrum_exponent", "1",
       "acceleration spectrum of a point-driven beam grows as f^0.5 per relative band (mobility ~ 1/sqrt(w), "
       "Cremer-Heckl)",
       &w.source_spectrum_exponent},
      {"waves", "polarisation_spread", "1",
       "mode conversion at joints turns the motion's direction: per unit, the strike direction plus this much of a "
       "random vector",
       &w.polarisation_spread},
      {"engine", "enabled", "flag",
       "true: the tractor's engine and hydraulic pump vibrate the chassis and, through the slew bearing, the boom (thesis "
       "4.2: heavy resonant vibration through the chassis from the boom hydraulics or the engine)",
       &en.enabled},
      {"engine", "rpm", "rpm", "engine speed while working the crane (the EEC1 frames on the bus say the same)",
       &en.rpm, kPositive},
      {"engine", "rpm_wander", "rpm", "the governor lets the speed wander by this much (sinusoidal), assumed",
       &en.rpm_wander},
      {"engine", "rpm_wander_period_s", "s", "period of that wander", &en.rpm_wander_period_s},
      {"engine", "chassis_rms_mps2", "m/s^2",
       "engine-order vibration on the chassis frame at unit 6, per crane: tenths of m/s^2 (a tractor's frame; "
       "whole-body vibration at the seat is of order 1 m/s^2, mostly ride), assumed",
       &en.chassis_rms_mps2},
      {"engine", "order_weights", "1",
       "shares of engine orders 1, 2 (the firing order of a four-cylinder four-stroke) and 4",
       std::span<double>(en.order_weights)},
      {"engine", "pump_pistons", "count",
       "axial-piston pump on the engine's shaft: its pressure ripple at pistons x shaft frequency (9 x 25 Hz)",
       &en.pump_pistons, at_least(1)},
      {"engine", "pump_rms_mps2", "m/s^2",
       "pump ripple at the slew column at full flow, per crane, assumed; it reaches the boom through the hoses and "
       "cylinders",
       &en.pump_rms_mps2},
      {"engine", "pump_idle_share", "1", "ripple with no joint moving (stand-by pressure), as a share of full flow's",
       &en.pump_idle_share, kShare},
      {"engine", "pump_full_flow_degps", "deg/s",
       "sum of the joints' commanded rates at which the pump delivers full flow", &en.pump_full_flow_degps},
      {"impacts", "soft_peak_mps2", "m/s^2",
       "softest strike at the source; above the thesis' 2.5 m/s^2 detection threshold after some metres; strengths are "
       "log-uniform between soft and hard",
       &im.soft_peak_mps2},
      {"impacts", "hard_peak_mps2", "m/s^2",
       "hardest strike at the source: a hammer or log on steel gives tens of g where it hits, so a hard strike near a "
       "unit clips the +-8 g range (issue 12)",
       &im.hard_peak_mps2},
      {"impacts", "rigid_rad_per_mps2", "rad per m/s^2",
       "rigid-body response: slew (side strikes) or lift (ground contact) jolt per unit of peak",
       &im.rigid_rad_per_mps2},
      {"impacts", "rigid_frequency_hz", "Hz", "boom's first rigid-body mode on its hydraulics under a strike, assumed",
       &im.rigid_frequency_hz},
      {"impacts", "rigid_decay_s", "s", "decay of that mode", &im.rigid_decay_s},
      {"impacts", "series", "count",
       "strike series per session, each at its own pose and extension (thesis 3.4.3 struck from the tool to the slew "
       "axis)",
       &im.series, at_least(1)},
      {"impacts", "strikes_per_span", "count",
       "strikes per span and series, at random positions stratified along the span (spans 1..5)", &im.strikes_per_span, at_least(1)},
      {"impacts", "interval_s", "s", "time between strikes (thesis 3.4.3: one person striking along the boom)",
       &im.interval_s, kPositive},
      {"impacts", "moving_share", "1", "share of strikes made while a joint moves slowly", &im.moving_share, kShare},
      {"impacts", "baits_per_series", "count",
       "transients per series that are not strikes on the boom (valve slams, chassis knocks)", &im.baits_per_series, kNonNegative},
      {"bait", "valve_slam_peak_mps2", "m/s^2",
       "structure-borne knock at the cylinder when a valve closes abruptly (pressure spike, Joukowsky dp = rho c v), "
       "at the source",
       &ba.valve_slam_peak_mps2},
      {"bait", "valve_slam_rise_s", "s",
       "rise time of that knock: a pressure spike is slower than a metal-on-metal contact, so it is poorer in high "
       "frequencies",
       &ba.valve_slam_rise_s, kPositive},
      {"bait", "chassis_knock_peak_mps2", "m/s^2",
       "something knocks the tractor (a door, a log against the frame), at the source beyond unit 6",
       &ba.chassis_knock_peak_mps2},
      {"bait", "tool_touch_peak_mps2", "m/s^2", "the tool set down on the ground during a drive",
       &ba.tool_touch_peak_mps2},
      {"reference", "scan_rate_hz", "Hz",
       "laser scanner rate, thesis 4.4.1: about 75 Hz; reference time is a scan time", &r.scan_rate_hz, kPositive},
      {"reference", "position_noise_m", "m", "where the striking object crosses the scan plane, assumed",
       &r.position_noise_m},
      {"reference", "time_jitter_s", "s",
       "scanner time stamp jitter on the laptop, assumed (INTERFACES: within about 20 ms)", &r.time_jitter_s},
      {"can", "rate_hz", "Hz", "INTERFACES section 3: about 100 Hz", &cn.rate_hz, kPositive},
      {"can", "ecu_crystal_ppm_max", "ppm", "ECU clock error, uniform in +-max", &cn.ecu_crystal_ppm_max},
      {"can", "latency_s", "s", "8-byte extended frame at 250 kbit/s (~0.5 ms) plus the adapter", &cn.latency_s},
      {"can", "jitter_s", "s", "adapter/USB time-stamp jitter, uniform 0..jitter", &cn.jitter_s},
      {"can", "angle_noise_deg", "deg",
       "noise of the ECU's joint-angle sensors (cylinder position sensors mapped to angles), assumed",
       &cn.angle_noise_deg},
      {"can", "extension_noise_m", "m", "noise of the extension sensor, assumed", &cn.extension_noise_m},
      {"can", "angle_offset_sigma_deg", "deg",
       "per crane and joint: the ECU's zero was set against an inclinometer at installation, assumed; the ECU is a "
       "measurement, not the truth",
       &cn.angle_offset_sigma_deg},
      {"can", "extension_offset_sigma_m", "m", "per crane: the extension sensor's zero, assumed",
       &cn.extension_offset_sigma_m},
      {"can", "scale_sigma", "1", "per crane and joint: scale error of the cylinder-stroke-to-angle map, assumed",
       &cn.scale_sigma},
      {"can", "angle_resolution_deg", "deg",
       "the ECU's angle resolution before encoding (a 12-bit conversion over ~90 deg of stroke), assumed",
       &cn.angle_resolution_deg},
      {"can", "extension_resolution_m", "m", "extension resolution (the 1 mm of the CAN encoding)",
       &cn.extension_resolution_m},
      {"can", "filter_time_constant_s", "s", "per crane: first-order low-pass of the ECU's sensor inputs, assumed",
       &cn.filter_time_constant_s},
      {"can", "processing_delay_s", "s",
       "per crane: the ECU sends the value of its previous control cycle (latency before the bus), assumed",
       &cn.processing_delay_s},
      {"can", "other_traffic_hz", "Hz",
       "engine EEC1 (0x0CF00400) that decoders must ignore; 0 = none of the other devices' traffic",
       &cn.other_traffic_hz},
      {"can", "other_ecu_rate_hz", "Hz",
       "PGN 0xFF10 from another source address (0x0CFF1081: another controller on the bus, INTERFACES section 3: "
       "another device)",
       &cn.other_ecu_rate_hz},
      {"can", "dm1_period_s", "s",
       "the ECU's diagnostic DM1 as a J1939 transport-protocol broadcast (TP.CM BAM 0x1CECFF80 + TP.DT 0x1CEBFF80, SAE "
       "J1939-21)",
       &cn.dm1_period_s},
      {"can", "dropout_rate_per_s", "1/s",
       "the USB-CAN adapter drops frames for a while (receive overrun), Poisson; assumed", &cn.dropout_rate_per_s},
      {"can", "dropout_s", "s", "length of a dropout", &cn.dropout_s},
      {"calibration", "poses", "count", "still poses per session, >= 8 (INTERFACES calib imu needs 6 or more)",
       &cb.poses, within(1, 99)},
      {"calibration", "pose_duration_s", "s", "length of each pose's recording; the sweep is compressed in time",
       &cb.pose_duration_s, kPositive},
      {"calibration", "start_temp_degC", "degC", "thesis 3.4.1: cooled to about -25 degC in a freezer",
       &cb.start_temp_degC},
      {"calibration", "end_temp_degC", "degC", "thesis 3.4.1: heated to over 50 degC with a hot air gun",
       &cb.end_temp_degC},
      {"calibration", "start_spread_degC", "degC", "units do not start at exactly the same temperature",
       &cb.start_spread_degC},
      {"dataset", "pose_s", "s",
       "length of each still calibration pose (crane-dev's have 60 s; shorter keeps a crane's data set quick to make)",
       &ds.pose_s, kPositive},
      {"dataset", "pose_start_degC", "degC",
       "units start each pose cold (out of a freezer or a cold morning), per unit", &ds.pose_start_degC},
      {"dataset", "pose_end_degC", "degC", "and warm to about this by the pose's end", &ds.pose_end_degC},
      {"dataset", "cal_drive_s", "s", "calibration drive (crane-dev README: about 140 s with pauses)", &ds.cal_drive_s, kPositive},
      {"dataset", "eval_drive_s", "s", "evaluation drive (about 210 s), another trajectory", &ds.eval_drive_s, kPositive},
      {"dataset", "session_ambient_degC", "degC",
       "outdoor temperature of a motion or strike session, per session (thesis 3.1: 20..30 degC in its experiments; a "
       "forestry crane also works on cool days); the die adds its self-heating, inside the calibration sweep",
       &ds.session_ambient_degC},
      {"dataset", "spare_unit", "flag",
       "true: a seventh unit (a spare, not in crane.toml) lies in the calibration fixture too", &ds.spare_unit},
      {"dataset", "reference_time_sigma_s", "s",
       "an operator notes the strike time (crane-dev README: within about 20 ms)", &ds.reference_time_sigma_s},
      {"dataset", "reference_time_max_s", "s", "the note's time error is clipped here", &ds.reference_time_max_s},
      {"dataset", "reference_position_sigma_m", "m", "and its position along the span (about 4 cm)",
       &ds.reference_position_sigma_m},
      {"dataset", "cal_drive_range_share", "1",
       "a hurried operator: the calibration drive keeps lift and transfer each within this share of their working "
       "range (a sub-interval drawn per crane); the evaluation drive uses all of it (issue 22)",
       &ds.cal_drive_range_share, within(0.4, 1.0)},
      {"dataset", "cal_drive_pause_share", "1",
       "the calibration drive pauses (motion.pause_range_s) after this share of its motions: the procedure asks for a "
       "pause after each (docs/pose.md); crane-dev's rests seven times in 140 s",
       &ds.cal_drive_pause_share, kShare},
      {"dataset", "cal_drive_step_scale", "1",
       "the calibration drive's lift and transfer moves are this many times a work drive's (docs/pose.md: each joint "
       "by 20 deg or more)",
       &ds.cal_drive_step_scale},
      {"dataset", "level_rests", "count",
       "rests of the calibration drive at which a digital level is read on segments 2 and 3 (cal_levels.csv)",
       &ds.level_rests, within(0.0, 50.0)},
      {"dataset", "work_level_rests", "count",
       "rests of the evaluation drive at which the level is read again (eval_levels.csv; 0: none): the check at the "
       "start of a shift that replay --levels re-zeroes the session from",
       &ds.work_level_rests, within(0.0, 50.0)},
      {"dataset", "level_sigma_deg", "deg", "the digital level's error (a 360-degree level: about 0.05 deg)",
       &ds.level_sigma_deg},
      {"dataset", "level_against_gravity", "flag",
       "true: the level reads against gravity (INTERFACES 5: from the horizontal; the chassis' tilt is in it); false: against "
       "the crane's column (a level zeroed on the crane), as crane-dev's readings are",
       &ds.level_against_gravity},
  };
}

std::string format_default(const Target& t) {
  if (const auto* d = std::get_if<double*>(&t)) return fmt::format("{}", **d);
  if (const auto* i = std::get_if<int*>(&t)) return fmt::format("{}", **i);
  if (const auto* u = std::get_if<uint64_t*>(&t)) return fmt::format("{}", **u);
  if (const auto* b = std::get_if<bool*>(&t)) return **b ? "true" : "false";
  if (const auto* s = std::get_if<std::string*>(&t)) return fmt::format("\"{}\"", **s);
  if (const auto* r = std::get_if<Range*>(&t)) return fmt::format("[{}, {}]", (**r)[0], (**r)[1]);
  const auto span = std::get<std::span<double>>(t);
  std::string out = "[";
  for (size_t k = 0; k < span.size(); ++k) out += fmt::format("{}{}", k ? ", " : "", span[k]);
  return out + "]";
}

[[noreturn]] void fail(std::string_view source, const toml::source_region& where, const std::string& what) {
  throw protocol::ParseError(std::string(source), where.begin.line, what);
}

double as_number(std::string_view source, const toml::node& n, const std::string& name) {
  if (auto v = n.value<double>(); v && std::isfinite(*v)) return *v;
  fail(source, n.source(), name + " must be a finite number");
}

// An integer: TOML's integer, or a float with no fraction (4.0, as the
// files before the typed fields wrote counts).
int64_t as_integer(std::string_view source, const toml::node& n, const std::string& name) {
  if (auto v = n.value_exact<int64_t>()) return *v;
  if (auto v = n.value_exact<double>(); v && std::isfinite(*v) && std::floor(*v) == *v && std::abs(*v) < 9e15)
    return static_cast<int64_t>(*v);
  fail(source, n.source(), name + " must be a whole number");
}

void assign(std::string_view source, const toml::node& n, const std::string& name, const Target& t) {
  if (auto* d = std::get_if<double*>(&t)) {
    **d = as_number(source, n, name);
  } else if (auto* i = std::get_if<int*>(&t)) {
    const int64_t v = as_integer(source, n, name);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      fail(source, n.source(), name + " is out of range");
    **i = static_cast<int>(v);
  } else if (auto* u = std::get_if<uint64_t*>(&t)) {
    const int64_t v = as_integer(source, n, name);
    if (v < 0) fail(source, n.source(), name + " must be >= 0");
    **u = static_cast<uint64_t>(v);
  } else if (auto* b = std::get_if<bool*>(&t)) {
    // true/false; 1 and 0 as the files before the typed flags wrote them.
    if (auto v = n.value_exact<bool>()) {
      **b = *v;
    } else if (auto w = n.value_exact<int64_t>(); w && (*w == 0 || *w == 1)) {
      **b = *w == 1;
    } else if (auto x = n.value_exact<double>(); x && (*x == 0.0 || *x == 1.0)) {
      **b = *x == 1.0;
    } else {
      fail(source, n.source(), name + " must be true or false");
    }
  } else if (auto* s = std::get_if<std::string*>(&t)) {
    auto v = n.value<std::string>();
    if (!v) fail(source, n.source(), name + " must be a string");
    **s = *v;
  } else if (auto* r = std::get_if<Range*>(&t)) {
    const auto* arr = n.as_array();
    if (arr == nullptr || arr->size() != 2) fail(source, n.source(), name + " must be an array [min, max]");
    const double lo = as_number(source, (*arr)[0], name), hi = as_number(source, (*arr)[1], name);
    if (lo > hi) fail(source, n.source(), name + " must be [min, max] with min <= max");
    **r = {lo, hi};
  } else {
    const auto span = std::get<std::span<double>>(t);
    const auto* arr = n.as_array();
    if (arr == nullptr || arr->size() != span.size()) {
      fail(source, n.source(), name + fmt::format(" must be an array of {} numbers", span.size()));
    }
    for (size_t k = 0; k < span.size(); ++k) span[k] = as_number(source, (*arr)[k], name);
  }
}

// Every number of the target (nothing for strings and flags).
std::vector<double> numbers(const Target& t) {
  if (const auto* d = std::get_if<double*>(&t)) return {**d};
  if (const auto* i = std::get_if<int*>(&t)) return {static_cast<double>(**i)};
  if (const auto* u = std::get_if<uint64_t*>(&t)) return {static_cast<double>(**u)};
  if (const auto* r = std::get_if<Range*>(&t)) return {(**r)[0], (**r)[1]};
  if (const auto* sp = std::get_if<std::span<double>>(&t)) return {sp->begin(), sp->end()};
  return {};
}

// Why the binding's value is outside its limits, or empty.
std::string limits_problem(const Binding& b) {
  for (const double v : numbers(b.target))
    if (!b.limits.holds(v)) {
      const std::string name = *b.section ? std::string(b.section) + "." + b.key : std::string(b.key);
      const auto& l = b.limits;
      if (std::isinf(l.hi)) return fmt::format("{} must be {} {}", name, l.lo_open ? ">" : ">=", l.lo);
      if (std::isinf(l.lo)) return fmt::format("{} must be {} {}", name, l.hi_open ? "<" : "<=", l.hi);
      return fmt::format("{} must lie in {}", name, l.text());
    }
  return {};
}

// What no single parameter's limits say: relations between them.
void validate(std::string_view source, const SimParams& p) {
  if (p.waves.band_hz[1] >= p.timing.sample_rate_hz / 2.0) {
    throw protocol::ParseError(std::string(source), 0, "waves.band_hz must stay below half of timing.sample_rate_hz");
  }
}

}  // namespace

std::vector<ParamInfo> describe_params() {
  SimParams defaults;
  std::vector<ParamInfo> out;
  for (const auto& b : bindings(defaults)) {
    out.push_back({b.section, b.key, b.unit, b.reason, format_default(b.target), b.limits.text()});
  }
  return out;
}

std::string limits_problem(const SimParams& p) {
  SimParams copy = p;  // bindings() points into its argument
  for (const auto& b : bindings(copy))
    if (std::string why = limits_problem(b); !why.empty()) return why;
  return {};
}

SimParams parse_sim_params(std::string_view text, std::string_view source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    fail(source, e.source(), std::string(e.description()));
  }
  SimParams p;
  auto table = bindings(p);
  auto find = [&](std::string_view section, std::string_view key) -> const Binding* {
    for (const auto& b : table) {
      if (section == b.section && key == b.key) return &b;
    }
    return nullptr;
  };
  bool have_version = false;
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key == "version") {
      const auto ver = v.value_exact<int64_t>();
      if (!ver || *ver != 1) fail(source, v.source(), "version must be 1");
      have_version = true;
      continue;
    }
    if (const auto* sub = v.as_table()) {
      for (const auto& [sk, sv] : *sub) {
        const Binding* b = find(key, sk.str());
        if (b == nullptr) fail(source, sv.source(), "unknown key '" + key + "." + std::string(sk.str()) + "'");
        assign(source, sv, key + "." + std::string(sk.str()), b->target);
        if (const std::string why = limits_problem(*b); !why.empty()) fail(source, sv.source(), why);
      }
      continue;
    }
    const Binding* b = find("", key);
    if (b == nullptr) fail(source, v.source(), "unknown key '" + key + "'");
    assign(source, v, key, b->target);
    if (const std::string why = limits_problem(*b); !why.empty()) fail(source, v.source(), why);
  }
  if (!have_version) throw protocol::ParseError(std::string(source), 0, "missing 'version = 1'");
  validate(source, p);
  return p;
}

SimParams load_sim_params(const std::filesystem::path& path) {
  return parse_sim_params(protocol::read_text_file(path), path.string());
}

}  // namespace boomsense::sim
