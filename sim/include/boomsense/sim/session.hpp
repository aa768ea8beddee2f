// Writing the simulator's datasets: recordings (INTERFACES section 2) as the
// client would write them, candump logs (section 3), truth CSVs, calibration
// sessions and the impact reference CSV.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "boomsense/crane/config.hpp"
#include "boomsense/protocol/frame.hpp"
#include "boomsense/protocol/recording.hpp"
#include "boomsense/sim/imu_model.hpp"
#include "boomsense/sim/motion_source.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/programme.hpp"
#include "boomsense/sim/rng.hpp"

namespace boomsense::sim {

// One IMU package and the path its frames take to the client.
struct UnitDevice {
  int unit = 1;
  uint32_t serial = 0;
  // Crystal: the device clock runs (1 + ppm(T) 1e-6) fast, ppm(T) =
  // crystal_ppm + tempco (T - 25) + cubic (T - 25)^3 (AT cut), T the die's.
  double crystal_ppm = 0.0;
  double crystal_tempco_ppm_per_degC = 0.0;
  double crystal_cubic_ppm_per_degC3 = 0.0;
  uint32_t counter0_us = 0;  // microsecond counter at true time 0
  double phase_s = 0.0;      // first sample's true time, in [0, 1 / rate)
  int server = 0;            // 0: cabin computer (USB); 1, 2: mini PCs (Ethernet)
  ImuErrors errors;
};

struct ServerClock {
  double offset_s = 0.0;  // server UTC - true UTC at true time 0
  double drift_ppm = 0.0;
};

struct Burst {
  double start_s = 0.0, duration_s = 0.0, extra_delay_s = 0.0;
};

// Every random draw that is not per frame: the same seed gives the same units
// in the motion and the calibration sessions.
struct Hardware {
  std::array<UnitDevice, 6> units;
  std::array<ServerClock, 3> servers;
  // Units beyond the crane's six (a spare in the calibration fixture; unit
  // numbers 7, 8, ...; the source must answer for them).
  std::vector<UnitDevice> spares;
};
Hardware draw_hardware(const SimParams& params, const crane::CraneConfig& crane, uint64_t seed);
// A spare unit's device (unit number `unit` >= 7), from the hardware seed.
UnitDevice draw_spare_unit(const SimParams& params, int unit, uint32_t serial, uint64_t seed);

// Rows of one session for all units, in the order the client receives them
// (per unit FIFO; across units by receive time, ties by unit).
class RecordingGenerator {
 public:
  // t0_s: true time of the session start on the units' counters (a later
  // calibration pose continues the same power-on); the source sees t - t0_s.
  RecordingGenerator(const SimParams& params, const Hardware& hw, UnitMotionSource& source, uint64_t seed, double t0_s,
                     double duration_s, int64_t epoch_us);
  ~RecordingGenerator();
  RecordingGenerator(const RecordingGenerator&) = delete;
  RecordingGenerator& operator=(const RecordingGenerator&) = delete;

  // Next row, false at the end.
  bool next(protocol::RecordingRow& row);
  uint64_t frames_sent() const;
  uint64_t frames_lost() const;

 private:
  struct Stream;
  std::vector<Stream*> streams_;
  std::shared_ptr<std::vector<Burst>> bursts_;                 // the boom switch's, shared by Ethernet units
  std::shared_ptr<std::array<std::vector<Burst>, 3>> stalls_;  // per server: it reads no USB for a while
};

// Live streaming: the frames every package sends, in true-time order, endless
// (the programme's last pose holds after its end). For virtual serial ports.
class LiveFrames {
 public:
  struct Item {
    double t_s = 0.0;  // true time of the sample
    int unit = 1;
    protocol::ImuFrame frame;
  };
  LiveFrames(const SimParams& params, const Hardware& hw, UnitMotionSource& source, uint64_t seed);
  Item next();

 private:
  struct Unit {
    UnitDevice dev;
    Mpu6050Model mpu;
    Rng rng;
    double period_s = 1e-3;
    uint64_t k = 0;
  };
  const TimingParams* timing_;
  UnitMotionSource* source_;
  std::vector<Unit> units_;
};

struct SessionOptions {
  ProgrammeKind kind = ProgrammeKind::kMotion;
  uint64_t seed = 1;
  double duration_s = 0.0;  // 0: the programme's own length
  std::filesystem::path out_dir;
  std::string command_line;  // written into headers
};

struct SessionSummary {
  std::vector<std::filesystem::path> files;
  uint64_t frames = 0;
  uint64_t lost = 0;
  double duration_s = 0.0;
  size_t impacts = 0;
};

// `boomsense sim --programme motion|impacts|random|still`: writes into out_dir
// (created if missing; an existing file is never overwritten):
// recording.tsv, can.log, truth.csv, impacts_truth.csv, impacts_reference.csv,
// labels.csv, units.json.
SessionSummary run_session(const SimParams& params, const crane::CraneConfig& crane, const SessionOptions& options);

// `--programme calibration`: calib_pose01.tsv ... (all six units still in one
// pose per file, die temperature swept), units.json.
SessionSummary run_calibration(const SimParams& params, const crane::CraneConfig& crane, const SessionOptions& options);

// Candump -l line of INTERFACES section 3 for the ECU frame (q rad, q4 m).
std::string format_ecu_candump(int64_t t_us, double q1_rad, double q2_rad, double q3_rad, double q4_m);

// `--programme dataset`: one crane's sessions in crane-dev's layout
// (/work/shared/crane-dev/README.md): crane.toml, calib/pose_1..8.tsv,
// motion/{cal,eval}.tsv + _can.log + _truth.csv, impacts/{cal,eval}.tsv +
// _ref.csv + _truth.csv. The crane (units, serials, mounting, boom, wave
// paths, ECU) comes from `hardware_seed`; the drives, strike sessions,
// temperatures and power-ons from options.seed. Files are created new.
SessionSummary run_dataset(const SimParams& params, const crane::CraneConfig& crane, const SessionOptions& options,
                           uint64_t hardware_seed);

}  // namespace boomsense::sim
