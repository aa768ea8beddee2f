#include "boomsense/crane/joint_reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace boomsense::crane {
namespace {
int64_t to_us(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }
}  // namespace

JointReferenceSeries::JointReferenceSeries(std::vector<JointReference> samples, double max_gap_s)
    : samples_(std::move(samples)), max_gap_s_(max_gap_s) {
  std::stable_sort(samples_.begin(), samples_.end(),
                   [](const JointReference& a, const JointReference& b) { return a.t_s < b.t_s; });
  const auto end = std::unique(samples_.begin(), samples_.end(), [](const JointReference& a, const JointReference& b) {
    return to_us(a.t_s) == to_us(b.t_s);
  });
  samples_.erase(end, samples_.end());
}

std::optional<JointState> JointReferenceSeries::at(double t_s) const {
  if (samples_.empty() || !std::isfinite(t_s)) return std::nullopt;
  const int64_t t_us = to_us(t_s);
  if (t_us < to_us(samples_.front().t_s) || t_us > to_us(samples_.back().t_s)) return std::nullopt;
  const auto it = std::lower_bound(samples_.begin(), samples_.end(), t_us,
                                   [](const JointReference& s, int64_t t) { return to_us(s.t_s) < t; });
  const int64_t b_us = to_us(it->t_s);
  if (b_us == t_us) return it->q;
  const JointReference& b = *it;
  const JointReference& a = *(it - 1);
  const int64_t a_us = to_us(a.t_s);
  if (static_cast<double>(b_us - a_us) > max_gap_s_ * 1e6) return std::nullopt;
  const double w = static_cast<double>(t_us - a_us) / static_cast<double>(b_us - a_us);
  JointState q = a.q;
  q.q1_rad = a.q.q1_rad + w * (b.q.q1_rad - a.q.q1_rad);
  q.q2_rad = a.q.q2_rad + w * (b.q.q2_rad - a.q.q2_rad);
  q.q3_rad = a.q.q3_rad + w * (b.q.q3_rad - a.q.q3_rad);
  q.q4_m = a.q.q4_m + w * (b.q.q4_m - a.q.q4_m);
  return q;
}

}  // namespace boomsense::crane
