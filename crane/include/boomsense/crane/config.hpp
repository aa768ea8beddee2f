// The crane TOML (INTERFACES section 4): `[units]` maps unit number to frame
// serial; an optional `[geometry]` table overrides the DH defaults.
//
//   version = 1
//   [units]
//   1 = 1193046
//   [geometry]
//   unit1_below_pivot_m = 0.8
//   unit6_position_m = [0.0, 0.0, 0.0]
//   [geometry.tip.link3]            # Table 1, i = 3 (any of the four keys)
//   a_m = 3.00
//   [geometry.unit3.link4]          # Table 2, unit 3, i = 4
//   d_m = 0.50                      # alpha_deg, a_m, d_m, theta_deg
//
// A link's joint variable is fixed by the tables and cannot be overridden.
// A `[can.reference]` table (the ECU's message layout) may be in the same
// file: can::load_reference_layout reads it; this parser leaves it alone.
// The `[units]` rule is this one for every program (the client included):
// keys 1..6, values 24-bit serials, each serial once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boomsense/crane/kinematics.hpp"

namespace boomsense::crane {

// Which unit plays which part in the estimator, by number (INTERFACES
// section 4: units 1..6 from the tool to the chassis). The design
// document's crane: unit 5 turns with the slew column, so its gyro about the
// slew axis is the slew rate; units 2-4 ride the booms and feel the slew's
// rigid-body acceleration; the joint angles (eqs. 8, 9) are computed from
// the gravity angles of units 3, 4 and 5, with unit 2 averaged in when it
// streams; the boom is still when units 3-5 rest. The tables of the geometry
// fix these roles (units 2-5 are the ends of its chains), so the crane TOML
// has no keys for them, and the equations (the slew axis in unit 5's frame,
// eqs. 8, 9 on units 3, 4, 5) admit no other: one constant, not a knob
// (issue 25: a configurable topology had one legal value). The pipeline
// takes the roles from here, not from literals.
struct CraneTopology {
  int slew_unit = 5;
  std::vector<int> boom_units{2, 3, 4};            // compensated for the slew's acceleration
  std::vector<int> angle_units{2, 3, 4, 5};        // gravity angles on the output grid (the grid waits for these)
  std::vector<int> required_angle_units{3, 4, 5};  // no joint angles without these
  std::vector<int> still_units{3, 4, 5};           // the boom is still when these rest
};
inline const CraneTopology kTopology{};

struct CraneConfig {
  std::map<int, uint32_t> serial_by_unit;  // unit 1..6 -> 24-bit serial
  Geometry geometry = default_geometry();
  // [telemetry] crane_id: names the crane beyond the cabin (MQTT topics
  // boomsense/<crane_id>/...); empty when the file has none.
  std::string crane_id;
  // [telemetry] sparkplug_group, sparkplug_host: the MQTT channel speaks
  // Sparkplug B in this group (docs/mqtt.md), with this primary host; empty
  // when the file has none.
  std::string sparkplug_group, sparkplug_host;

  // The unit that owns `serial`, if any.
  std::optional<int> unit_of_serial(uint32_t serial) const;
};

// Throws protocol::ParseError "FILE:LINE: what" (the TOML line where known)
// on unreadable files, syntax errors, unknown units/links/keys, serials
// outside 24 bits or used twice.
CraneConfig load_crane_config(const std::filesystem::path& path);
// Why `id` cannot be a crane id (1..64 characters of A-Z a-z 0-9 . _ -, so
// that it is one MQTT topic level), or an empty string.
std::string crane_id_problem(std::string_view id);

CraneConfig parse_crane_config(std::string_view toml_text, std::string_view source_name);

}  // namespace boomsense::crane
