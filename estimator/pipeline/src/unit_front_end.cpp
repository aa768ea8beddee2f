#include "boomsense/pipeline/unit_front_end.hpp"

#include "boomsense/protocol/frame.hpp"

namespace boomsense::pipeline {
namespace {

Eigen::Vector3d to_eigen(const calibration::Vec3& v) { return {v[0], v[1], v[2]}; }

}  // namespace

UnitFrontEnd::UnitFrontEnd(UnitFrontEndParams params)
    : params_(std::move(params)), clock_(params_.clock), temperature_(params_.temperature) {}

void UnitFrontEnd::set_path_delay(double min_delay_s) {
  clock_.set_min_delay_s(min_delay_s);
  status_.path_delay_s = min_delay_s;
}

bool UnitFrontEnd::restarted(int64_t device_us, int64_t recv_us) const {
  // The unit restarted (power cycle): its counter starts again near 0, which
  // the unwrapper reads as a step back, or, after an hour's run, as a leap
  // forward across a wrap. Everything keyed on the old counter starts over at
  // once (the aligner alone sees a step back only reset_after_s later, and
  // maps those frames seconds back); the filters keep their state, the cabin
  // time goes on. Not a restart: a stalled link (receive time runs ahead of
  // the counter, then frames come in a burst) or frames dropped at the
  // source while it was stalled (the counter then runs ahead by the stall):
  // both are seconds, a wrap's leap is minutes. A step back must also be one
  // against the receive time.
  if (last_device_us_ == INT64_MIN) return false;
  constexpr int64_t kWrapLeapMin_us = 60'000'000;
  const auto restart_threshold_us = static_cast<int64_t>(clock_.params().reset_threshold_s * 1e6);
  const int64_t device_step_us = device_us - last_device_us_;
  const int64_t recv_step_us = recv_us - status_.last_recv_us;
  const int64_t disagreement_us = device_step_us - recv_step_us;
  // A row that is old on both clocks (a line moved back in a file) is out
  // of order, not a restart.
  return (device_step_us < -restart_threshold_us && disagreement_us < -restart_threshold_us) ||
         disagreement_us > kWrapLeapMin_us;
}

IntakeResult UnitFrontEnd::push(const protocol::RecordingRow& row, calibration::CalibrationSet& imu_cal) {
  IntakeResult out;
  int64_t device_us = unwrap_.unwrap(row.frame.device_us, row.recv_time_us);
  if (restarted(device_us, row.recv_time_us)) {
    out.restarted = true;
    ++status_.counter_restarts;
    unwrap_ = timing::CounterUnwrapper{};
    // A new aligner keeps the path delay measured (set_path_delay).
    timing::ClockAlignerParams clock_params = clock_.params();
    clock_ = timing::ClockAligner(clock_params);
    device_us = unwrap_.unwrap(row.frame.device_us, row.recv_time_us);
    last_device_us_ = INT64_MIN;
  }
  if (last_device_us_ != INT64_MIN && device_us <= last_device_us_) {
    out.intake = device_us == last_device_us_ ? Intake::kDuplicate : Intake::kOutOfOrder;
    return out;
  }
  last_device_us_ = device_us;
  const int64_t t_us = clock_.push(row.frame.device_us, row.recv_time_us);
  const double t_s = static_cast<double>(t_us) * 1e-6;
  if (!(t_s > last_sample_s_)) {
    out.intake = Intake::kRejectedTime;
    return out;
  }
  last_sample_s_ = t_s;

  // Temperature: causal smoothing (the zero-delay filter needs the future).
  const double temp_degC = temperature_.update(t_s, protocol::temp_raw_to_degC(row.frame.temp_raw));
  const calibration::CalibratedSample cal = imu_cal.apply(row, temp_degC);
  status_.serial = row.frame.serial;
  ++status_.frames;
  status_.last_recv_us = row.recv_time_us;
  status_.temp_degC = temp_degC;
  status_.clock_offset_s = static_cast<double>(t_us - device_us) * 1e-6;
  status_.clock_drift_ppm = clock_.estimate().drift_ppm;
  out.t_s = t_s;
  out.gyro_radps = params_.gyro_correction * to_eigen(cal.gyro_radps);
  out.accel_mps2 = to_eigen(cal.accel_mps2);
  if (params_.accel_correction) out.accel_mps2 = params_.accel_correction->apply(out.accel_mps2);
  return out;
}

UnitFrontEndState UnitFrontEnd::state() const {
  UnitFrontEndState s;
  s.unwrap = unwrap_.state();
  s.clock = clock_.state();
  s.temperature = temperature_.state();
  s.last_device_us = last_device_us_;
  s.last_sample_s = last_sample_s_;
  s.status = status_;
  return s;
}

void UnitFrontEnd::set_state(const UnitFrontEndState& state) {
  unwrap_.set_state(state.unwrap);
  clock_.set_state(state.clock);
  temperature_.set_state(state.temperature);
  last_device_us_ = state.last_device_us;
  last_sample_s_ = state.last_sample_s;
  status_ = state.status;
}

}  // namespace boomsense::pipeline
