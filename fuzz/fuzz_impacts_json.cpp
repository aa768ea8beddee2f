// The impact calibration, impacts.json (calibration_files/calibration_files.hpp), on
// arbitrary bytes.
// Properties:
//  * every error is a one-line ParseError naming the file, its line (if
//    any) in the input;
//  * an accepted calibration's detector parameters are finite and in range;
//  * written back and read again it writes the very same file (round trip).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "boomsense/calibration_files/calibration_files.hpp"
#include "boomsense/protocol/files.hpp"
#include "fuzz_support.hpp"

namespace bpl = boomsense::pipeline;
namespace cf = boomsense::calibration_files;

namespace {

void check_accepted(const bpl::ImpactCalibration& cal) {
  static boomsense::fuzz::ScratchFile output("impacts-out", ".json");
  const auto& b = cal.band;
  FUZZ_CHECK(b.highpass_hz > 0 && b.highpass_hz < 0.5 * b.sample_rate_hz, "highpass_hz");
  FUZZ_CHECK(std::isfinite(b.trigger_snr) && std::isfinite(b.participate_snr) && std::isfinite(b.rise_ratio) &&
                 std::isfinite(b.floor_tau_s) && b.trigger_snr > 0 && b.participate_snr > 0 && b.rise_ratio > 0 &&
                 b.floor_tau_s > 0,
             "band detector parameters");
  const auto& d = cal.design_document_detector;
  FUZZ_CHECK(std::isfinite(d.tau_margin_mps2) && std::isfinite(d.window_s) && d.window_s > 0,
             "design-document detector parameters");
  for (const double v : d.trigger_threshold_mps2) FUZZ_CHECK(std::isfinite(v), "trigger_threshold_mps2 not finite");
  for (const double v : d.tau_min_mps2) FUZZ_CHECK(std::isfinite(v), "tau_min_mps2 not finite");

  auto write = [](const bpl::ImpactCalibration& c, const std::filesystem::path& p) {
    cf::write_impact_calibration(c, p);
  };
  const auto w = boomsense::fuzz::write_read_write(output, cal, write, cf::read_impact_calibration);
  FUZZ_CHECK(w.second == w.first, "a calibration written back reads as another");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static boomsense::fuzz::ScratchFile input("impacts", ".json");
  return boomsense::fuzz::file_reader_target<boomsense::protocol::ParseError>(
      input, data, size, cf::read_impact_calibration, check_accepted);
}
