// The crane TOML (crane/config.hpp, INTERFACES 4) and its [can.reference]
// table (can/reference.hpp), on arbitrary text.
// Properties:
//  * an error is one line naming the file, and its line (if any) exists;
//  * an accepted [units] maps units 1..6 to distinct 24-bit serials;
//  * an accepted geometry is finite and gives finite positions for every
//    unit at a few joint states;
//  * an accepted reference layout validates, and decodes any payload of its
//    length to finite joint values (NaN only for an absent signal).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "boomsense/can/reference.hpp"
#include "boomsense/crane/config.hpp"
#include "boomsense/crane/kinematics.hpp"
#include "boomsense/protocol/files.hpp"
#include "fuzz_support.hpp"

namespace bcr = boomsense::crane;
namespace bc = boomsense::can;

namespace {

void check_error(const std::runtime_error& e, std::string_view text) {
  const std::string what = e.what();
  FUZZ_CHECK(what.rfind("crane.toml", 0) == 0, "the error does not name the file: " + what);
  FUZZ_CHECK(what.find('\n') == std::string::npos, "the error is not one line");
  if (const auto* pe = dynamic_cast<const boomsense::protocol::ParseError*>(&e))
    FUZZ_CHECK(boomsense::fuzz::line_exists(pe->line(), text), "the error names a line not in the input: " + what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = boomsense::fuzz::as_text(data, size);
  try {
    const bcr::CraneConfig config = bcr::parse_crane_config(text, "crane.toml");
    std::set<uint32_t> serials;
    for (const auto& [unit, serial] : config.serial_by_unit) {
      FUZZ_CHECK(unit >= 1 && unit <= 6, "a unit outside 1..6");
      FUZZ_CHECK(serial <= 0xFFFFFFu, "a serial beyond 24 bits");
      FUZZ_CHECK(serials.insert(serial).second, "a serial used twice");
      FUZZ_CHECK(config.unit_of_serial(serial) == unit, "unit_of_serial disagrees");
    }
    const bcr::Kinematics kinematics(config.geometry);
    for (const double q : {0.0, 0.7, -2.0}) {
      bcr::JointState state;
      state.q1_rad = q;
      state.q2_rad = q / 2;
      state.q3_rad = -q;
      state.q4_m = 2.0 + q;
      for (int unit = 1; unit <= 6; ++unit) {
        const Eigen::Vector3d p = kinematics.unit_frame(unit, state).translation();
        FUZZ_CHECK(p.allFinite(), "a unit's position is not finite for unit " + std::to_string(unit));
      }
    }
  } catch (const std::runtime_error& e) {
    check_error(e, text);
  }

  try {
    const bc::ReferenceLayout layout = bc::parse_reference_layout_toml(text, "crane.toml");
    bc::validate(layout);  // must not throw
    for (const uint8_t fill : {uint8_t{0x00}, uint8_t{0x7F}, uint8_t{0x80}, uint8_t{0xFF}}) {
      const std::vector<uint8_t> payload(layout.length_bytes, fill);
      const auto sample = bc::decode_reference_payload(layout, payload.data(), payload.size(), 1'000'000);
      FUZZ_CHECK(sample.has_value(), "a payload of the layout's length does not decode");
      const bc::SignalLayout* signals[4] = {&layout.q1_rad, &layout.q2_rad, &layout.q3_rad, &layout.q4_m};
      const double values[4] = {sample->q.q1_rad, sample->q.q2_rad, sample->q.q3_rad, sample->q.q4_m};
      for (size_t i = 0; i < 4; ++i)
        FUZZ_CHECK(signals[i]->present ? std::isfinite(values[i]) : std::isnan(values[i]),
                   "a decoded joint value is not finite (or an absent one not NaN)");
    }
  } catch (const std::invalid_argument& e) {
    FUZZ_CHECK(false, std::string("validate() refused an accepted layout: ") + e.what());
  } catch (const std::runtime_error& e) {
    check_error(e, text);
  }
  return 0;
}
