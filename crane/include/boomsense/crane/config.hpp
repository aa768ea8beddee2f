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
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string_view>

#include "boomsense/crane/kinematics.hpp"

namespace boomsense::crane {

struct CraneConfig {
  std::map<int, uint32_t> serial_by_unit;  // unit 1..6 -> 24-bit serial
  Geometry geometry = default_geometry();

  // The unit that owns `serial`, if any.
  std::optional<int> unit_of_serial(uint32_t serial) const;
};

// Throws std::runtime_error "FILE: what" (with the TOML line where known) on
// unreadable files, syntax errors, unknown units/links/keys, serials outside
// 24 bits or used twice.
CraneConfig load_crane_config(const std::filesystem::path& path);
CraneConfig parse_crane_config(std::string_view toml_text, std::string_view source_name);

}  // namespace boomsense::crane
