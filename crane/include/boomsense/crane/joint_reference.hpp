// The joint reference: the crane's joints as an outside measurement gives
// them (the ECU's CAN messages, INTERFACES section 3), one sample a time on
// the cabin clock, and a series of them with the one interpolation rule that
// replay, calibration, report and the live page all use.
//
// Rule (JointReferenceSeries::at):
//  - valid only inside [first, last] sample time, both ends included;
//  - at a sample's own time: that sample;
//  - between two neighbours at most max_gap_s apart: q1..q4 linear in time
//    (q5 and the sway are the earlier sample's; the ECU does not send them);
//  - between two neighbours further apart: no reference (a lost stretch of
//    the log is not bridged). Default 0.1 s: ten periods of the 100 Hz ECU.
// Times are resolved to the microsecond, the resolution of the recording and
// of the CAN log: the query and the samples are rounded to integer
// microseconds before comparing and weighting, so no precision is lost in
// differences of epoch-sized seconds (1.7e9 s carries only ~0.24 us in a
// double) and a query at a sample's stamp gets that sample exactly.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "boomsense/crane/joint_state.hpp"

namespace boomsense::crane {

struct JointReference {
  double t_s = 0.0;  // cabin clock, UTC epoch seconds
  JointState q;
};

class JointReferenceSeries {
 public:
  static constexpr double kDefaultMaxGap_s = 0.1;

  JointReferenceSeries() = default;
  // Sorts by time (stable); of samples at the same instant only the first
  // is kept (two values at one time cannot be interpolated between).
  explicit JointReferenceSeries(std::vector<JointReference> samples, double max_gap_s = kDefaultMaxGap_s);

  // The reference at t_s by the rule above; nullopt where there is none.
  std::optional<JointState> at(double t_s) const;

  bool empty() const { return samples_.empty(); }
  size_t size() const { return samples_.size(); }
  double first_s() const { return samples_.empty() ? 0.0 : samples_.front().t_s; }
  double last_s() const { return samples_.empty() ? 0.0 : samples_.back().t_s; }
  double max_gap_s() const { return max_gap_s_; }
  const std::vector<JointReference>& samples() const { return samples_; }

 private:
  std::vector<JointReference> samples_;
  double max_gap_s_ = kDefaultMaxGap_s;
};

}  // namespace boomsense::crane
