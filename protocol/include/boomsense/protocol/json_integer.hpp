// Integers read from JSON documents (the calibration files). nlohmann's
// get<int>() of a float (1e40) or of an integer beyond the target type is
// undefined behaviour (UBSan; found by fuzz_impacts_json): read only a JSON
// integer, and only in [lo, hi]. Header-only and generic in the JSON type,
// so protocol/ does not depend on nlohmann-json.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace boomsense::protocol {

// Throws std::runtime_error "WHAT must be an integer LO..HI".
template <typename Json>
int64_t json_integer(const Json& value, std::string_view what, int64_t lo, int64_t hi) {
  const auto fail = [&] {
    throw std::runtime_error(std::string(what) + " must be an integer " + std::to_string(lo) + ".." +
                             std::to_string(hi));
  };
  if (!value.is_number_integer()) fail();
  if (value.is_number_unsigned()) {
    const auto u = value.template get<uint64_t>();
    if (hi < 0 || u > static_cast<uint64_t>(hi)) fail();
    return static_cast<int64_t>(u);
  }
  const auto v = value.template get<int64_t>();
  if (v < lo || v > hi) fail();
  return v;
}

}  // namespace boomsense::protocol
