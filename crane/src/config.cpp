#include "boomsense/crane/config.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include <toml++/toml.h>

#include "boomsense/protocol/files.hpp"

namespace boomsense::crane {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

[[noreturn]] void fail(std::string_view source, const toml::source_region& where, const std::string& what) {
  throw protocol::ParseError(std::string(source), where.begin.line, what);
}

double number(std::string_view source, const toml::node& node, const std::string& key) {
  if (auto v = node.value<double>()) {
    if (!std::isfinite(*v)) fail(source, node.source(), key + " must be finite");
    return *v;
  }
  fail(source, node.source(), key + " must be a number");
}

int parse_index(std::string_view source, const toml::node& where, std::string_view key, std::string_view prefix, int lo,
                int hi) {
  if (key.substr(0, prefix.size()) != prefix) {
    fail(source, where.source(), "unknown key '" + std::string(key) + "'");
  }
  const std::string_view digits = key.substr(prefix.size());
  int i = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), i);
  if (digits.empty() || digits.front() == '-' || digits.front() == '+' || ptr != digits.data() + digits.size() ||
      (ec != std::errc() && ec != std::errc::result_out_of_range)) {
    fail(source, where.source(), "unknown key '" + std::string(key) + "'");
  }
  if (ec == std::errc::result_out_of_range || i < lo || i > hi) {
    fail(
        source, where.source(),
        "'" + std::string(key) + "' is not in " + std::string(prefix) + std::to_string(lo) + ".." + std::to_string(hi));
  }
  return i;
}

void override_link(std::string_view source, const toml::table& t, const std::string& name, DhLink& link) {
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (key == "alpha_deg")
      link.alpha_rad = number(source, v, name + "." + key) * kDeg;
    else if (key == "a_m")
      link.a_m = number(source, v, name + "." + key);
    else if (key == "d_m")
      link.d_m = number(source, v, name + "." + key);
    else if (key == "theta_deg")
      link.theta_rad = number(source, v, name + "." + key) * kDeg;
    else
      fail(source, v.source(), "unknown key '" + name + "." + key + "' (alpha_deg, a_m, d_m, theta_deg)");
  }
}

const toml::table& as_table(std::string_view source, const toml::node& n, const std::string& name) {
  const auto* t = n.as_table();
  if (t == nullptr) fail(source, n.source(), name + " must be a table");
  return *t;
}

void parse_geometry(std::string_view source, const toml::table& g, Geometry& geometry) {
  for (const auto& [k, v] : g) {
    const std::string key(k.str());
    if (key == "unit1_below_pivot_m") {
      geometry.unit1_below_pivot_m = number(source, v, "geometry." + key);
    } else if (key == "unit6_position_m") {
      const auto* arr = v.as_array();
      if (arr == nullptr || arr->size() != 3) fail(source, v.source(), "geometry.unit6_position_m must be [x, y, z]");
      for (size_t i = 0; i < 3; ++i) {
        geometry.unit6_position_m[static_cast<Eigen::Index>(i)] =
            number(source, (*arr)[i], "geometry.unit6_position_m");
      }
    } else if (key == "tip") {
      for (const auto& [lk, lv] : as_table(source, v, "geometry.tip")) {
        const int i = parse_index(source, lv, lk.str(), "link", 1, 4);
        override_link(source, as_table(source, lv, "geometry.tip." + std::string(lk.str())),
                      "geometry.tip." + std::string(lk.str()), geometry.tip_links[static_cast<size_t>(i - 1)]);
      }
    } else if (key.rfind("unit", 0) == 0) {
      const int unit = parse_index(source, v, key, "unit", 2, 5);
      UnitChain& chain = geometry.unit_chains[static_cast<size_t>(unit - 2)];
      const int last = chain.first_link + static_cast<int>(chain.links.size()) - 1;
      for (const auto& [lk, lv] : as_table(source, v, "geometry." + key)) {
        const int i = parse_index(source, lv, lk.str(), "link", chain.first_link, last);
        override_link(source, as_table(source, lv, "geometry." + key + "." + std::string(lk.str())),
                      "geometry." + key + "." + std::string(lk.str()),
                      chain.links[static_cast<size_t>(i - chain.first_link)]);
      }
    } else {
      fail(source, v.source(), "unknown key 'geometry." + key + "'");
    }
  }
}

}  // namespace

std::optional<int> CraneConfig::unit_of_serial(uint32_t serial) const {
  for (const auto& [unit, s] : serial_by_unit) {
    if (s == serial) return unit;
  }
  return std::nullopt;
}

CraneConfig parse_crane_config(std::string_view text, std::string_view source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    fail(source, e.source(), std::string(e.description()));
  }
  CraneConfig config;
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key == "version") {
      // value_exact: integers only. toml++'s value<int64_t>() converts a
      // float such as 1e114 with an undefined cast (fuzz_crane_toml, UBSan).
      const auto ver = v.value_exact<int64_t>();
      if (!ver || *ver != 1) fail(source, v.source(), "version must be 1");
    } else if (key == "units") {
      std::set<uint32_t> seen;
      for (const auto& [uk, uv] : as_table(source, v, "units")) {
        const std::string ukey(uk.str());
        if (ukey.size() != 1 || ukey[0] < '1' || ukey[0] > '6') {
          fail(source, uv.source(), "units: '" + ukey + "' is not a unit number 1..6");
        }
        const auto serial = uv.value_exact<int64_t>();
        if (!serial || *serial < 0 || *serial > 0xFFFFFF) {
          fail(source, uv.source(), "units." + ukey + ": serial must be an integer in 0..16777215");
        }
        const auto s = static_cast<uint32_t>(*serial);
        if (!seen.insert(s).second)
          fail(source, uv.source(), "units." + ukey + ": serial " + std::to_string(s) + " used twice");
        config.serial_by_unit[ukey[0] - '0'] = s;
      }
    } else if (key == "geometry") {
      parse_geometry(source, as_table(source, v, "geometry"), config.geometry);
    } else if (key == "telemetry") {
      for (const auto& [tk, tv] : as_table(source, v, "telemetry")) {
        const std::string tkey(tk.str());
        if (tkey != "crane_id" && tkey != "sparkplug_group" && tkey != "sparkplug_host")
          fail(source, tv.source(),
               "unknown key 'telemetry." + tkey + "' (crane_id, sparkplug_group, sparkplug_host)");
        const auto id = tv.value<std::string>();
        if (!id) fail(source, tv.source(), "telemetry." + tkey + " must be a string");
        // Each is one MQTT topic level (Sparkplug's group and host ids too).
        const std::string problem = crane_id_problem(*id);
        if (!problem.empty()) fail(source, tv.source(), "telemetry." + tkey + " " + problem);
        (tkey == "crane_id" ? config.crane_id : tkey == "sparkplug_group" ? config.sparkplug_group
                                                                           : config.sparkplug_host) = *id;
      }
    } else if (key == "can") {
      // [can.reference]: the ECU's message layout, read by can/
      // (can::load_reference_layout) from the same file.
      (void)as_table(source, v, "can");
    } else {
      fail(source, v.source(), "unknown key '" + key + "'");
    }
  }
  return config;
}

std::string crane_id_problem(std::string_view id) {
  if (id.empty()) return "is empty";
  if (id.size() > 64) return "is longer than 64 characters";
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == '-';
    if (!ok) return std::string("holds '") + c + "' (an MQTT topic level: A-Z a-z 0-9 . _ - only)";
  }
  return {};
}

CraneConfig load_crane_config(const std::filesystem::path& path) {
  return parse_crane_config(protocol::read_text_file(path), path.string());
}

}  // namespace boomsense::crane
