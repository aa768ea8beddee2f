// The joint-angle calibration, pose.json (calibration_files/calibration_files.hpp),
// on arbitrary bytes.
// Properties:
//  * an error is a one-line ParseError naming the file, its line (if any)
//    in the input;
//  * an accepted calibration has finite offsets, and for each unit a finite
//    gyro correction near a rotation and unit-length axes;
//  * written back and read again it writes the same file, numbers equal to
//    their last bits (round trip).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/protocol/files.hpp"
#include "fuzz_support.hpp"

namespace bpl = boomsense::pipeline;
namespace cf = boomsense::calibration_files;

namespace {
// Equal up to the last bits of a number: reading normalises the axes
// again, which may move a unit vector's last bit.
bool close(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    return std::abs(x - y) <= 1e-12 * std::max(1.0, std::abs(x));
  }
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_object()) {
    for (const auto& [key, value] : a.items())
      if (!b.contains(key) || !close(value, b.at(key))) return false;
    return true;
  }
  if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i)
      if (!close(a[i], b[i])) return false;
    return true;
  }
  return a == b;
}

void check_accepted(const boomsense::pose::PoseCalibration& cal) {
  static boomsense::fuzz::ScratchFile output("pose-out", ".json");
  FUZZ_CHECK(std::isfinite(cal.beta2_rad) && std::isfinite(cal.beta3_rad), "an offset not finite");
  FUZZ_CHECK(!cal.beta3_unit2_rad || std::isfinite(*cal.beta3_unit2_rad), "beta3_unit2 not finite");
  FUZZ_CHECK(std::isfinite(cal.fit_spread_deg), "fit_spread_deg not finite");
  for (const auto& g : cal.gyro) {
    if (!g) continue;
    FUZZ_CHECK(g->correction.allFinite() && std::abs(g->correction.determinant() - 1.0) <= 0.5,
               "a gyro correction not near a rotation");
    FUZZ_CHECK(std::abs(g->slew_axis.norm() - 1.0) < 1e-9, "a slew axis not of unit length");
    FUZZ_CHECK(!g->joint_axis || std::abs(g->joint_axis->norm() - 1.0) < 1e-9, "a joint axis not of unit length");
    FUZZ_CHECK(std::isfinite(g->joint_gain) && std::isfinite(g->slew_gain) && std::isfinite(g->residual_radps),
               "a gyro gain not finite");
  }

  auto write = [](const boomsense::pose::PoseCalibration& c, const std::filesystem::path& p) {
    cf::write_pose_calibration(c, p);
  };
  const auto w = boomsense::fuzz::write_read_write(output, cal, write, cf::read_pose_calibration);
  FUZZ_CHECK(close(nlohmann::json::parse(w.second), nlohmann::json::parse(w.first)),
             "a calibration written back reads as another");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static boomsense::fuzz::ScratchFile input("pose", ".json");
  return boomsense::fuzz::file_reader_target<boomsense::protocol::ParseError>(
      input, data, size, cf::read_pose_calibration, check_accepted);
}
