// The steps calib pose shares with and without an ECU (issues 22, 23):
// pass 1's log of the units, the accelerometers and gyros refined at the
// rests, the pass-2 runs (nominal, lever probes, gyros as calibrated), the
// held-out choice of the model and its final fit. pose_heldout.cpp (the ECU)
// and pose_levels.cpp (a digital level) supply the rests and the reference.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "boomsense/offline/pose_drive.hpp"

namespace boomsense::offline::flow {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDeg = kPi / 180.0;

// Every angle unit's calibrated accelerometer and gyro in 10 ms means (pass 1).
class UnitLog {
 public:
  struct Bin {
    double t_s = 0;
    Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();  // sums; divide by n
    Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
    double temp_degC = 0;
    int n = 0;
  };
  void add(int unit, double t_s, const Eigen::Vector3d& accel, const Eigen::Vector3d& gyro, double temp_degC);
  const std::vector<Bin>& bins(int unit) const { return bins_[static_cast<size_t>(unit)]; }
  // Means over [t0, t1]: accelerometer and temperature; gyro. nullopt without data.
  std::optional<std::pair<Eigen::Vector3d, double>> mean(int unit, double t0, double t1) const;
  std::optional<Eigen::Vector3d> mean_gyro(int unit, double t0, double t1) const;
  double first_s() const;
  double last_s() const;

 private:
  std::array<std::vector<Bin>, 7> bins_{};
};

// Pass 1: the recording through the pipeline with the IMU calibration alone,
// every sample of units 2..5 into the log (and to `also`, e.g. the ECU's gyro
// fit).
void run_pass1(const calibration_files::PipelineInputs& in, const std::filesystem::path& recording,
               const crane::JointReferenceSeries* reference, const pipeline::PipelineParams& pp,
               const ReplayProgress& progress, UnitLog& log,
               const std::function<void(pipeline::Pipeline&)>& attach = {});

// One output-grid point of a pass-2 run.
struct GridPoint {
  double t_s = 0;
  std::array<double, 7> gamma_rad{};
  std::array<bool, 7> valid{};
  double slew_rate_radps = 0;  // the slew unit's gyro
  double lift_rate_radps = 0, transfer_rate_radps = 0;  // units 4 and 3's gyros about their joints
};

struct Runs {
  // The probes shift every clamp along e1, e2 and the joint's axis; plain:
  // the gyros as calibrated.
  std::vector<GridPoint> nominal, probe1, probe2, probe3, plain;
  pipeline::PipelineStats stats;  // of the nominal run
};
// The five pass-2 runs of `base` (angles not fitted; with a reference, it
// drives the motion compensation).
Runs run_passes(const calibration_files::PipelineInputs& in, const std::filesystem::path& recording,
                const crane::JointReferenceSeries* reference, const pose::PoseCalibration& base,
                const pipeline::PipelineParams& pp, const PoseDriveParams& params, const ReplayProgress& progress);
// The lever gradients of grid point i (from the probes).
void set_levers(const Runs& runs, size_t i, double probe_m, pose::ModelSample& s);

// q2 for unit 4, q2 + q3 for units 2 and 3 (parallel axes, Table 1
// alpha3 = 0), none for unit 5.
double joint_turn(int unit, const crane::JointState& q);

// The accelerometers of units 2..4 refined from the rests and calib imu's
// poses (accel_refinement.hpp). theta(unit, rest): the unit's angle relation
// at the rest (RestObservation::theta_rad), nullopt where unknown;
// bend(rest): the bending regressors there.
void refine_accelerometers(const calibration_files::PipelineInputs& in, const crane::Kinematics& kin,
                           const UnitLog& log, const std::vector<DriveRest>& rests,
                           const std::function<std::optional<double>(int, size_t)>& theta,
                           const std::function<std::array<double, 2>(size_t)>& bend, const PoseDriveParams& params,
                           pose::PoseCalibration& base, HeldOutReport& ho);

// The gyro corrections of units 2..5 (those `units` names, when given)
// refined by gravity between consecutive rests (gyro_refinement.hpp), the
// rests' up vectors through base.accel; base.gyro as the starting point
// (none: identity). `again`: a second refinement, from the identity against
// refined accelerometers; one that is not kept leaves base.gyro as it was.
// A unit refined again has its report line replaced.
void refine_gyros_by_gravity(const crane::Kinematics& kin, const UnitLog& log, const std::vector<DriveRest>& rests,
                             const PoseDriveParams& params, pose::PoseCalibration& base, HeldOutReport& ho,
                             const std::vector<int>& units = {2, 3, 4, 5}, bool again = false);

// The held-out choice with the gyros corrected and without (or the terms
// given), the final fit on every part, the calibration around it: betas,
// model, accelerometers, gyros, envelope (from the samples' reference),
// notes. Throws std::runtime_error naming `what` when nothing can be fitted.
pose::PoseCalibration choose_and_fit(const std::vector<pose::ModelSample>& with_gyros,
                                     const std::vector<pose::ModelSample>& without_gyros,
                                     const pose::PoseModelTerms& allowed, const PoseDriveParams& params,
                                     const pose::PoseCalibration& base, size_t rests, size_t slews,
                                     const std::string& what, HeldOutReport& ho,
                                     pose::GyroDecision gyros = pose::GyroDecision::kMustHelp);

// What a drive lacks for the terms (calib pose warns each).
void note_lacks(double q2_lo, double q2_hi, double q3_lo, double q3_hi, size_t rests,
                const std::vector<SlewPhase>& slews, HeldOutReport& ho);

// The report's in-sample part: `cal`'s model, as replay will run it,
// against the reference on the samples `use` accepts (errors in deg), unit
// 2's part and the calibration itself. Returns how many samples it used.
size_t report_in_sample(const pose::PoseCalibration& cal, const std::vector<pose::ModelSample>& samples,
                      const std::function<bool(const pose::ModelSample&)>& use, PoseFitReport& fit);

std::string fmt(int decimals, double value);

}  // namespace boomsense::offline::flow
