// Decodes the client's CAN pose stream (--can-out-log) with the project's
// own candump reader and the crane TOML's [can.output] layout, and compares
// it with the ECU's reference log. Used by egress_test.py.
//   can_out_check CRANE.toml POSE_CAN.log ECU_CAN.log
// Prints `can_out_check frames=N rate_hz=R median_interval_ms=I claims=C q2_rmse_deg=X q3_rmse_deg=Y
// q2_median_abs_deg=.. q3_median_abs_deg=.. compared=M other=K`
// and exits 0, or one line why and 1 (a bad line, no frames, nothing compared).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

#include "boomsense/can/j1939.hpp"
#include "boomsense/can/pose_output.hpp"
#include "boomsense/can/reference.hpp"

int main(int argc, char** argv) {
  using namespace boomsense;
  if (argc != 4) {
    std::fprintf(stderr, "usage: can_out_check CRANE.toml POSE_CAN.log ECU_CAN.log\n");
    return 2;
  }
  try {
    const can::ReferenceLayout reference = can::load_reference_layout(argv[1]);
    const can::PoseOutputConfig out = can::load_pose_output(argv[1], reference);
    const can::ReferenceLog ecu = can::load_reference_log(argv[3], reference);
    can::CandumpReader reader(argv[2], can::CandumpBadLine::kFail);
    uint64_t frames = 0, claims = 0, other = 0, compared = 0;
    double t_first = 0, t_last = 0, sq2 = 0, sq3 = 0;
    std::vector<double> intervals_s, abs_e2, abs_e3;
    constexpr double kDeg = 180.0 / 3.14159265358979323846;
    while (auto rec = reader.next()) {
      const can::CanFrame& f = rec->frame;
      const can::J1939Id id = can::decode_j1939_id(f.id);
      if (f.extended && id.pgn == can::kPgnAddressClaimed && id.source == out.layout.source) {
        ++claims;
        continue;
      }
      if (!f.extended || f.id != out.layout.identifier()) {
        ++other;
        continue;
      }
      const auto q = can::decode_reference_payload(out.layout, f.data.data(), f.len, f.t_us);
      if (!q) {
        std::printf("can_out_check: %s:%llu: pose frame of %u bytes\n", argv[2],
                    static_cast<unsigned long long>(reader.line_number()), f.len);
        return 1;
      }
      if (frames == 0) t_first = q->t_s;
      if (frames > 0) intervals_s.push_back(q->t_s - t_last);
      t_last = q->t_s;
      ++frames;
      if (const auto r = ecu.series.at(q->t_s)) {
        const double e2 = (q->q.q2_rad - r->q2_rad) * kDeg, e3 = (q->q.q3_rad - r->q3_rad) * kDeg;
        sq2 += e2 * e2;
        sq3 += e3 * e3;
        abs_e2.push_back(std::abs(e2));
        abs_e3.push_back(std::abs(e3));
        ++compared;
      }
    }
    if (frames < 2 || compared == 0) {
      std::printf("can_out_check: %s: %llu pose frames, %llu compared with the ECU\n", argv[2],
                  static_cast<unsigned long long>(frames), static_cast<unsigned long long>(compared));
      return 1;
    }
    const auto median = [](std::vector<double>& v) {
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    const double median_s = median(intervals_s);
    std::printf("can_out_check frames=%llu rate_hz=%.2f median_interval_ms=%.3f claims=%llu q2_rmse_deg=%.3f "
                "q3_rmse_deg=%.3f q2_median_abs_deg=%.3f q3_median_abs_deg=%.3f compared=%llu other=%llu\n",
                static_cast<unsigned long long>(frames), static_cast<double>(frames - 1) / (t_last - t_first),
                median_s * 1e3,
                static_cast<unsigned long long>(claims), std::sqrt(sq2 / static_cast<double>(compared)),
                std::sqrt(sq3 / static_cast<double>(compared)), median(abs_e2), median(abs_e3),
                static_cast<unsigned long long>(compared),
                static_cast<unsigned long long>(other));
    return 0;
  } catch (const std::exception& e) {
    std::printf("can_out_check: %s\n", e.what());
    return 1;
  }
}
