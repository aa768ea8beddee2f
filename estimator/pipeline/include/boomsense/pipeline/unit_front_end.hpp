// One unit's intake: a recording row of its serial -> one calibrated sample
// on the cabin clock, or the reason it is none.
//
//   device counter unwrapped (32 -> 64 bit) -> restart detection (a power
//   cycle starts the counter and its clock alignment over) -> duplicate and
//   out-of-order frames dropped (the filters need time order) -> device time
//   aligned to the cabin clock -> a receive clock stepped back refused ->
//   causal temperature smoothing -> the IMU calibration at that temperature
//   -> the pose calibration's gyro and accelerometer corrections.
//
// Params are what the calibrations say; State is what the unit's stream has
// taught so far: restoring a state into a front end of the same params goes
// on bit-exactly. No I/O (the calibration set's warnings go to its sink).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <optional>

#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration/preprocess.hpp"
#include "boomsense/pose/accel_correction.hpp"
#include "boomsense/protocol/recording.hpp"
#include "boomsense/timing/clock_aligner.hpp"
#include "boomsense/timing/counter_unwrap.hpp"

namespace boomsense::pipeline {

struct UnitFrontEndParams {
  timing::ClockAlignerParams clock;
  calibration::CausalTemperatureSmoother::Params temperature;
  Eigen::Matrix3d gyro_correction = Eigen::Matrix3d::Identity();  // from the pose calibration
  std::optional<pose::AccelCorrection> accel_correction;          // from the pose calibration
};

// What the unit's stream looks like (the live status shows it).
struct UnitIntakeStatus {
  uint32_t serial = 0;
  uint64_t frames = 0;  // samples taken
  int64_t last_recv_us = 0;
  double temp_degC = 0;       // smoothed
  double clock_offset_s = 0;  // cabin - device
  double clock_drift_ppm = 0;
  double path_delay_s = 0;        // minimum delay of its path, as the client measured it (0: unknown)
  uint64_t counter_restarts = 0;  // its device counter went back (a power cycle): alignment started over
};

struct UnitFrontEndState {
  timing::CounterUnwrapState unwrap;
  timing::ClockAlignerState clock;
  calibration::CausalTemperatureSmoother::State temperature;
  int64_t last_device_us = INT64_MIN;  // extended counter of the newest frame taken (INT64_MIN: none yet)
  // The aligned time of the newest sample taken: a receive clock stepped
  // back is refused here, before any consumer (the filter, on_unit_sample).
  double last_sample_s = -std::numeric_limits<double>::infinity();
  UnitIntakeStatus status;
};

enum class Intake {
  kSample,        // a new sample: t_s, accel, gyro hold it
  kDuplicate,     // same device time again
  kOutOfOrder,    // device time before the newest
  kRejectedTime,  // its cabin time is not after the newest (the receive clock stepped back)
};

struct IntakeResult {
  Intake intake = Intake::kSample;
  bool restarted = false;  // the counter restarted with this row (counted in the status)
  double t_s = 0;          // cabin time
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();
};

class UnitFrontEnd {
 public:
  explicit UnitFrontEnd(UnitFrontEndParams params = {});

  // `imu_cal` calibrates the row (the set warns once per serial).
  IntakeResult push(const protocol::RecordingRow& row, calibration::CalibrationSet& imu_cal);
  // The minimum delay of the unit's path (the client's measurement): the
  // clock alignment subtracts it from then on.
  void set_path_delay(double min_delay_s);

  const UnitFrontEndParams& params() const { return params_; }
  const UnitIntakeStatus& status() const { return status_; }
  UnitFrontEndState state() const;
  void set_state(const UnitFrontEndState& state);

 private:
  bool restarted(int64_t device_us, int64_t recv_us) const;

  UnitFrontEndParams params_;
  timing::CounterUnwrapper unwrap_;
  timing::ClockAligner clock_;
  calibration::CausalTemperatureSmoother temperature_;
  int64_t last_device_us_ = INT64_MIN;
  double last_sample_s_ = -std::numeric_limits<double>::infinity();
  UnitIntakeStatus status_;
};

}  // namespace boomsense::pipeline
