// The one estimator pipeline: boomsense-client (live) and `boomsense replay`
// / `calib pose` / `calib impacts` (offline) push the same recording rows
// through it in arrival order.
//
// Per frame: unit from the crane TOML's [units] -> device clock aligned to
// the cabin clock -> causal temperature smoothing and the IMU calibration ->
// the gyro's correction from the pose calibration -> the joints' rates
// (JointRateEstimator: slew, lift, transfer from the gyros) -> the boom's
// rigid-body acceleration at the unit subtracted -> DCM attitude filter ->
// StillnessDetector. Then, on the
// OutputGrid of the cabin clock, once every unit the angles need has passed a
// grid time (a watermark: late Ethernet units are waited for, never
// extrapolated): the angle units' gammas interpolated to that time -> joint
// angles (eqs. 8, 9). The calibrated accelerations feed the impact detector;
// its events are located on the boom by the locator the impact calibration
// chose. Which unit does what comes from
// crane::CraneTopology. No I/O, no clock reads: time comes from the rows.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "boomsense/attitude/dcm_ekf.hpp"
#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration/preprocess.hpp"
#include "boomsense/crane/config.hpp"
#include "boomsense/crane/joint_reference.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/impacts/band_detector.hpp"
#include "boomsense/impacts/detector.hpp"
#include "boomsense/impacts/locator.hpp"
#include "boomsense/impacts/locator_selection.hpp"
#include "boomsense/pipeline/joint_rate.hpp"
#include "boomsense/pipeline/output_grid.hpp"
#include "boomsense/pipeline/stillness.hpp"
#include "boomsense/pipeline/unit_front_end.hpp"
#include "boomsense/pose/joint_angles.hpp"
#include "boomsense/protocol/recording.hpp"
#include "boomsense/timing/clock_aligner.hpp"
#include "boomsense/timing/counter_unwrap.hpp"

namespace boomsense::pipeline {

inline constexpr int kUnits = 6;

enum class DetectorKind { kBand, kDesignDocument };

// The impact calibration: which detector with which settings, and the
// locator chosen by cross-validation (with the design document's kept for
// comparison).
struct ImpactCalibration {
  int version = 2;
  DetectorKind detector = DetectorKind::kBand;
  impacts::BandDetectorParams band;
  impacts::DesignDocumentDetectorParams design_document_detector;
  impacts::ImpactLocator locator;
  nlohmann::json selection;  // what the cross-validation measured (for the user; not used to locate)
};


// The attitude filter as the pipeline runs it on a crane: the improved
// variant with a 1 s accelerometer low-pass instead of BROAD's 3 s. On a
// boom the gyro's uncalibrated gain and cross-axis errors (+-2 % in the
// MPU-6050 datasheet) turn a 15 deg/s slew into a false tilt rate of up to
// 0.3 deg/s, which a long low-pass lets accumulate. Chosen on the pose
// benchmark's calibration drive (in-sample max error), then confirmed on
// the held-out seeds (docs/performance.md, pose).
attitude::Params crane_attitude_params();

struct PipelineParams {
  attitude::Params attitude = crane_attitude_params();
  bool compensate_slew = true;         // subtract the slew's rigid-body acceleration (ours)
  bool compensate_boom_motion = true;  // ... and the lift's and transfer's (ours)
  OutputGridParams grid;               // joint-angle grid: 10 ms, units lagging 0.25 s not waited for
  double joint_rate_tau_s = 0.02;      // JointRateParams::tau_s; its gap is attitude.max_gap_s [s]
  StillnessParams still;               // "still": 0.5 deg/s, 0.15 m/s^2, low-passed over 0.5 s
  double gamma_history_s = 1.0;        // gammas kept for the grid's interpolation (> grid.max_unit_lag_s) [s]
  double default_extension_m = 2.0;    // q4 when no reference gives it [m]
  bool detect_impacts = true;          // run the detector (located only with an impact calibration)
  // Each unit's attitude filter starts from the mean of its first samples
  // over this long, if its gyro stays below filter_start_rate_radps
  // meanwhile (else from the first sample, as the filter would): one sample
  // of a boom that rings is 1-2 deg off its mean. 0: the first sample. [s]
  double filter_start_s = 0.2;
  double filter_start_rate_radps = 2.0 * 3.14159265358979323846 / 180.0;
  // The detector when no impact calibration says which (calibration sessions).
  DetectorKind detector = DetectorKind::kBand;
  impacts::BandDetectorParams band_detector;
  impacts::DesignDocumentDetectorParams design_document_detector;
};

// What the attitude side knows of a unit (the front end knows the rest).
struct UnitAttitudeStatus {
  double last_t_s = 0;  // aligned cabin time of the latest sample
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d transient_mps2 = Eigen::Vector3d::Zero();
  bool at_rest = false;
  bool seen = false;
};

// A unit as the pipeline sees it: its intake and its attitude.
struct UnitState : UnitIntakeStatus, UnitAttitudeStatus {};

// An angle unit's gravity angle at one of its samples, kept for the output
// grid's interpolation.
struct GammaPoint {
  double t_s;
  double gamma_rad;
  bool at_rest;  // still by the pipeline's own test (filter-independent)
};

// A unit's attitude filter starts from the mean of its first samples
// (PipelineParams::filter_start_s): the sums so far.
struct FilterStart {
  bool started = false;
  double t_s = 0;
  Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero(), gyro_sum = Eigen::Vector3d::Zero();
  int n = 0;
};

struct UnitPipelineState {
  UnitFrontEndState front;
  FilterStart start;
  attitude::State filter;
  StillnessState stillness;
  UnitAttitudeStatus attitude;
  std::deque<GammaPoint> gammas;
};

struct AngleOutput {
  double t_s = 0;
  double q2_rad = 0, q3_rad = 0;
  double q1_rate_radps = 0;           // slew rate from the slew unit's gyro
  double q1_rad = 0;                  // integrated slew (relative to the start; drifts slowly)
  // Lift and transfer rates from units 4 and 3's gyros (the compensation's).
  double q2_rate_radps = 0, q3_rate_radps = 0;
  std::array<double, 7> gamma_rad{};  // by unit number, the angle units' (pose::PoseSample's layout)
  std::array<bool, 7> gamma_valid{};  // the unit's filter had an estimate at t_s (not before its start)
  bool still = false;                 // the topology's still units at rest
  // The estimate lies outside what the calibration drive showed (its poses,
  // or a faster slew): an extrapolation (pose::check_envelope).
  bool q2_extrapolated = false, q3_extrapolated = false;
};

struct ImpactOutput {
  impacts::ImpactEvent event;
  impacts::ImpactLocation location;  // the calibrated locator's
  double span2_scale = 1.0;          // the telescope's travel-time scale the locator used
};

struct PipelineStats {
  uint64_t rows = 0;
  uint64_t unknown_serial = 0;
  uint64_t duplicates = 0;    // same unit, same device time again
  uint64_t out_of_order = 0;  // device time before the latest
  uint64_t counter_restarts = 0;  // a unit's device counter went back by more than the aligner's reset threshold
  // Samples the attitude filter refused: their cabin time went back (a
  // receive clock stepped back), or a value was not finite. Never silent:
  // the tools report them (offline::describe_dropped).
  uint64_t rejected_time = 0;
  uint64_t rejected_non_finite = 0;
  uint64_t angles = 0;
  uint64_t impacts = 0;
  uint64_t rejected_impacts = 0;
};

// Everything a Pipeline has learnt from its input, apart from what it was
// built from (crane, calibrations, params): set_state() into a new Pipeline
// of the same construction, and it goes on bit-exactly (what the callbacks
// were given is theirs, not the state's). Not in it: the calibration set's
// once-per-serial warnings (a restored pipeline may warn again).
struct PipelineState {
  std::array<UnitPipelineState, kUnits> units;
  JointRateState slew, lift, transfer;
  OutputGridState grid;
  std::variant<impacts::BandDetector::State, impacts::DesignDocumentDetector::State> detector;
  impacts::Span2TrackerState span2;
  bool have_reference = false;
  crane::JointState q_current;
  double newest_s = -1e300;
  PipelineStats stats;
};

class Pipeline {
 public:
  // `pose_cal` may be absent (calibration drive: gammas only, angles as
  // NaN); `impact_cal` absent: no impact output.
  Pipeline(crane::CraneConfig crane, calibration::CalibrationSet imu_cal, std::optional<pose::PoseCalibration> pose_cal,
           std::optional<ImpactCalibration> impact_cal, PipelineParams params = {});
  // Moved, never copied: a copy would share the callbacks' captures. To fork
  // a pipeline, build another and set_state() it.
  Pipeline(Pipeline&&) = default;
  Pipeline& operator=(Pipeline&&) = default;
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  void push(const protocol::RecordingRow& row);
  // A joint reference sample (the ECU's CAN), optional, in time order. The
  // pipeline uses the latest one: q4 for the arcs of impact location, and,
  // while no pose calibration exists (fitting it), q2 and q3 for the slew
  // compensation.
  void push_reference(const crane::JointReference& ref);
  // The minimum delay of the path of the unit with `serial` (the client's
  // `# path` measurement, INTERFACES section 2): its clock alignment
  // subtracts it from then on. Units of other serials ignore it.
  void set_path_delay(uint32_t serial, double min_delay_s);
  // End of input: emits the remaining grid points and open impact events.
  void finish();

  std::function<void(const AngleOutput&)> on_angles;
  std::function<void(const ImpactOutput&)> on_impact;
  // Every detected event before location (what the impact calibration pairs
  // with its reference strikes), with span 2's length when a reference gives
  // the extension (else nullopt).
  std::function<void(const impacts::ImpactEvent&, std::optional<double> span2_length_m)> on_impact_event;
  // Every sample of every unit as the filter gets it: calibrated and
  // corrected, before the motion compensation (for calibration fits).
  std::function<void(int unit, double t_s, const Eigen::Vector3d& accel_mps2, const Eigen::Vector3d& gyro_radps)>
      on_unit_sample;
  // Every sample of every unit after the attitude filter (for calibration fits).
  std::function<void(int unit, double t_s, const attitude::Output&)> on_attitude;

  const PipelineStats& stats() const { return stats_; }
  // A unit as the pipeline sees it (a copy of its two parts' status).
  UnitState unit(int unit) const;
  // Its intake's status alone, without the copy (per-sample callers).
  const UnitIntakeStatus& intake(int unit) const { return units_[static_cast<size_t>(unit - 1)].front.status(); }
  const crane::Kinematics& kinematics() const { return kinematics_; }
  // Latest joint state the pipeline believes (estimate, or reference q4).
  const crane::JointState& current_pose() const { return q_current_; }

  PipelineState state() const;
  // Throws std::invalid_argument for a state of another construction (the
  // other detector kind, or its buffers of another length).
  void set_state(const PipelineState& state);

 private:
  struct Unit {
    UnitFrontEnd front;
    FilterStart start;
    attitude::DcmEkf filter;
    StillnessDetector stillness;
    UnitAttitudeStatus attitude;
    std::deque<GammaPoint> gammas;  // recent, for the output grid (angle units)
    // Its roles (crane::CraneTopology).
    bool slew = false, boom = false, angle = false, still = false, required = false;
    pose::PlaneAxes axes;  // angle units
    Eigen::Vector3d position_offset_m =
        Eigen::Vector3d::Zero();  // the clamp's offset (unit frame), for the compensation
  };

  void process_unit_sample(int unit, Unit& u, double t_s, const Eigen::Vector3d& accel, const Eigen::Vector3d& gyro);
  void emit_grid();
  void emit_angles(double t_s);
  bool gamma_at(const Unit& u, double t_s, double& gamma, bool& at_rest) const;
  void handle_events();
  std::optional<double> span2_length_m() const;

  crane::CraneConfig crane_;
  crane::Kinematics kinematics_;
  calibration::CalibrationSet imu_cal_;
  std::optional<pose::PoseCalibration> pose_cal_;
  std::optional<ImpactCalibration> impact_cal_;
  PipelineParams params_;
  std::array<Unit, kUnits> units_;
  Eigen::Vector3d slew_axis_ = Eigen::Vector3d::UnitZ();  // in the slew unit's frame
  // The joints' motion from the gyros: slew (the slew unit), lift (unit 4),
  // transfer (unit 3 less the lift).
  JointRateEstimator slew_, lift_, transfer_;
  OutputGrid grid_;
  std::variant<impacts::BandDetector, impacts::DesignDocumentDetector> detector_;
  impacts::EventDetector& detector();
  impacts::Span2Tracker span2_;
  bool angles_calibrated_ = false;
  bool have_reference_ = false;
  crane::JointState q_current_;
  double newest_s_ = -1e300;
  PipelineStats stats_;
};

}  // namespace boomsense::pipeline
