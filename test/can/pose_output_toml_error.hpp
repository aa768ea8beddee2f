// What parse_pose_output_toml says of a crane.toml text, or empty when it
// takes it: the CAN output tests' common check of refused tables.
#pragma once

#include <stdexcept>
#include <string>

#include "boomsense/can/pose_output.hpp"
#include "boomsense/can/reference.hpp"
#include "error_message.hpp"

inline std::string pose_output_toml_error(const std::string& toml) {
  return boomsense::testing::error_message(
      [&] { boomsense::can::parse_pose_output_toml(toml, "crane.toml", boomsense::can::ReferenceLayout{}); });
}
