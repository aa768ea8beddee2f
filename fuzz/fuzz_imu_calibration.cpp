// A unit's IMU calibration file, imu-<serial>.json (calibration/
// imu_calibration.hpp), on arbitrary bytes.
// Properties:
//  * an error is a one-line ParseError naming the file, its line (if any)
//    in the input;
//  * an accepted calibration has a 24-bit serial, a finite gravity,
//    a finite temperature range, finite knots in ascending temperature with
//    gains in (0.5, 2), and applies to any sample as finite values;
//  * written back and read again it writes the very same file (round trip).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "boomsense/calibration/imu_calibration.hpp"
#include "boomsense/calibration_files/imu_calibration_file.hpp"
#include "boomsense/protocol/files.hpp"
#include "fuzz_support.hpp"

namespace bcal = boomsense::calibration;
namespace cf = boomsense::calibration_files;

namespace {
bool finite3(const bcal::Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

void check_accepted(const bcal::ImuCalibration& cal) {
  static boomsense::fuzz::ScratchFile output("imu-calibration-out", ".json");
  FUZZ_CHECK(cal.serial <= 0xFFFFFFu, "a serial beyond 24 bits");
  FUZZ_CHECK(std::isfinite(cal.gravity_mps2), "gravity not finite");
  FUZZ_CHECK(std::isfinite(cal.min_degC) && std::isfinite(cal.max_degC) && cal.min_degC <= cal.max_degC,
             "temperature range");
  FUZZ_CHECK(finite3(cal.accel_cross), "accel_cross not finite");
  FUZZ_CHECK(!cal.knots.empty(), "no knots");
  for (size_t i = 0; i < cal.knots.size(); ++i) {
    const auto& k = cal.knots[i];
    FUZZ_CHECK(std::isfinite(k.temp_degC) && finite3(k.accel_bias_mps2) && finite3(k.gyro_bias_radps),
               "a knot not finite");
    for (const double g : k.accel_gain) FUZZ_CHECK(g > 0.5 && g < 2.0, "a gain outside (0.5, 2)");
    if (i > 0) FUZZ_CHECK(k.temp_degC > cal.knots[i - 1].temp_degC, "knots not ascending");
  }
  for (const double t : {cal.min_degC - 10.0, 0.5 * (cal.min_degC + cal.max_degC), cal.max_degC + 10.0}) {
    const bcal::Vec3 s{3.0, -9.0, 1.0};
    FUZZ_CHECK(finite3(cal.accel_mps2(s, t)) && finite3(cal.gyro_radps(s, t)), "calibrated values not finite");
  }

  auto write = [](const bcal::ImuCalibration& c, const std::filesystem::path& p) { cf::write_calibration(c, p); };
  const auto w = boomsense::fuzz::write_read_write(output, cal, write, cf::read_calibration);
  FUZZ_CHECK(w.second == w.first, "a calibration written back reads as another");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static boomsense::fuzz::ScratchFile input("imu-calibration", ".json");
  return boomsense::fuzz::file_reader_target<boomsense::protocol::ParseError>(input, data, size, cf::read_calibration,
                                                                              check_accepted);
}
