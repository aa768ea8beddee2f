// The crane TOML (crane/config.hpp, INTERFACES 4) and its [can.reference]
// table (can/reference.hpp), on arbitrary text.
// Properties:
//  * an error is one line naming the file, and its line (if any) exists;
//  * an accepted [units] maps units 1..6 to distinct 24-bit serials;
//  * an accepted geometry is finite and gives finite positions for every
//    unit at a few joint states;
//  * an accepted reference layout validates, and decodes any payload of its
//    length to finite joint values (NaN only for an absent signal);
//  * an accepted [can.output] (issue 27: messages, [[can.output.sensor]])
//    sends at least one kind of message, from distinct addresses below 248,
//    none the ECU's, with distinct NAMEs, from boom units 2..4;
//  * [telemetry]'s Sparkplug ids, when accepted, are topic levels.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "boomsense/can/pose_output.hpp"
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

  try {
    const bc::ReferenceLayout ecu;
    const bc::PoseOutputConfig out = bc::parse_pose_output_toml(text, "crane.toml", ecu);
    FUZZ_CHECK(out.proprietary || !out.sensors.empty(), "an output that sends nothing");
    const std::vector<uint8_t> addresses = bc::output_addresses(out);
    std::set<uint8_t> distinct(addresses.begin(), addresses.end());
    FUZZ_CHECK(distinct.size() == addresses.size(), "two messages of the output share an address");
    std::set<uint64_t> names;
    if (out.proprietary) names.insert(out.name);
    for (const auto& sensor : out.sensors) {
      FUZZ_CHECK(sensor.unit >= 2 && sensor.unit <= 4, "a sensor of a unit that is not on the boom");
      FUZZ_CHECK(sensor.source < 248 && sensor.source != ecu.source, "a sensor on a reserved or the ECU's address");
      FUZZ_CHECK(sensor.priority <= 7, "a priority beyond 7");
      FUZZ_CHECK(names.insert(sensor.name).second, "two addresses claimed with one NAME");
    }
  } catch (const std::runtime_error& e) {
    check_error(e, text);
  }
  try {
    const bcr::CraneConfig config = bcr::parse_crane_config(text, "crane.toml");
    for (const std::string* id : {&config.sparkplug_group, &config.sparkplug_host})
      FUZZ_CHECK(id->empty() || bcr::crane_id_problem(*id).empty(), "a Sparkplug id that is no topic level");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
