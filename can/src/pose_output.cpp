#include "boomsense/can/pose_output.hpp"

#include <toml++/toml.h>

#include <optional>

#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>

#include "boomsense/can/j1939.hpp"
#include "boomsense/protocol/files.hpp"

namespace boomsense::can {

PoseOutputConfig default_pose_output() {
  PoseOutputConfig c;
  c.layout.priority = 3;  // as the ECU's pose message: a controller may close a loop on it
  c.layout.pgn = 0xFF11;
  c.layout.source = 0xB0;
  return c;
}

uint64_t sensor_name(uint64_t base, unsigned instance) noexcept {
  constexpr uint64_t kInstanceMask = 0x1Full << 35;  // J1939-81 NAME: function instance, bits 35-39
  return (base & ~kInstanceMask) | ((static_cast<uint64_t>(instance) & 0x1Fu) << 35);
}

std::vector<SlopeSensorConfig> default_slope_sensors(uint64_t base_name) {
  // The main boom, the outer boom and its telescope: the boom's three units.
  return {SlopeSensorConfig{4, 0xB1, sensor_name(base_name, 1), 3},
          SlopeSensorConfig{3, 0xB2, sensor_name(base_name, 2), 3},
          SlopeSensorConfig{2, 0xB3, sensor_name(base_name, 3), 3}};
}

void validate_sensors(const PoseOutputConfig& c, const ReferenceLayout& reference) {
  if (!c.proprietary && c.sensors.empty())
    throw std::invalid_argument("messages must name \"proprietary\", \"standard\" or both");
  if (c.sensors.size() > 8) throw std::invalid_argument("at most 8 sensors");
  std::set<uint8_t> sources;
  std::set<uint64_t> names;
  if (c.proprietary) {
    sources.insert(c.layout.source);
    names.insert(c.name);
  }
  for (size_t i = 0; i < c.sensors.size(); ++i) {
    const SlopeSensorConfig& s = c.sensors[i];
    const std::string which = "sensor " + std::to_string(i + 1);
    if (s.unit < 2 || s.unit > 4)
      throw std::invalid_argument(which + ": unit " + std::to_string(s.unit) +
                                  " is not a boom unit (2, 3 or 4: the units on the booms)");
    if (s.source >= 248)
      throw std::invalid_argument(which + ": source_address " + std::to_string(s.source) +
                                  " is reserved by J1939 (248..253 special tools, 254 null, 255 global)");
    if (s.source == reference.source)
      throw std::invalid_argument(which + ": source_address " + std::to_string(s.source) +
                                  " is the ECU's (can.reference.source_address)");
    if (!sources.insert(s.source).second)
      throw std::invalid_argument(which + ": source_address " + std::to_string(s.source) +
                                  " is taken by another message of the output (each sensor has its own address)");
    if (!names.insert(s.name).second)
      throw std::invalid_argument(which + ": its NAME is another's (each address is claimed with its own NAME)");
    if (s.priority > 7) throw std::invalid_argument(which + ": priority must be 0..7");
  }
}

std::vector<uint8_t> output_addresses(const PoseOutputConfig& c) {
  std::vector<uint8_t> out;
  if (c.proprietary) out.push_back(c.layout.source);
  for (const auto& s : c.sensors) out.push_back(s.source);
  return out;
}

void validate_pose_output(const ReferenceLayout& output, const ReferenceLayout& reference) {
  validate(output);
  if (output.length_bytes > kClassicMaxLen)
    throw std::invalid_argument("length must be 1..8 bytes (the output is one frame, no transport protocol)");
  if (output.source >= 248)
    throw std::invalid_argument("source_address " + std::to_string(output.source) +
                                " is reserved by J1939 (248..253 special tools, 254 null, 255 global)");
  if (output.source == reference.source)
    throw std::invalid_argument("source_address " + std::to_string(output.source) +
                                " is the ECU's (can.reference.source_address): choose another address");
  if (output.identifier() == reference.identifier())
    throw std::invalid_argument("the identifier equals the ECU's reference message");
}

PoseOutputConfig parse_pose_output_toml(std::string_view toml_text, std::string_view where,
                                        const ReferenceLayout& reference) {
  PoseOutputConfig c = default_pose_output();
  c.layout = parse_layout_table(toml_text, where, "output", c.layout);
  const std::string w(where);
  // parse_layout_table has validated the text and its keys; read the one
  // key of our own.
  const toml::table doc = toml::parse(toml_text, w);
  const toml::node* table = doc["can"]["output"].node();
  if (const toml::node* n = doc["can"]["output"]["name"].node()) {
    const auto v = n->value_exact<int64_t>();
    if (!v)
      throw protocol::ParseError(w, n->source().begin.line,
                                 "can.output.name must be an integer (the 64-bit J1939 NAME)");
    c.name = static_cast<uint64_t>(*v);  // TOML integers are signed 64-bit: the bit pattern is the NAME
  }
  const auto fail = [&](const toml::node* at, const std::string& reason) {
    const toml::node* line_of = at != nullptr ? at : table;
    throw protocol::ParseError(w, line_of != nullptr ? line_of->source().begin.line : 0, reason);
  };
  bool standard = false;
  if (const toml::node* m = doc["can"]["output"]["messages"].node()) {
    const toml::array* list = m->as_array();
    if (list == nullptr || list->empty())
      fail(m, "can.output.messages must be a list of \"proprietary\" and \"standard\"");
    c.proprietary = false;
    for (const toml::node& item : *list) {
      const auto v = item.value_exact<std::string>();
      if (v && *v == "proprietary" && !c.proprietary) {
        c.proprietary = true;
      } else if (v && *v == "standard" && !standard) {
        standard = true;
      } else {
        fail(&item, "can.output.messages: " + (v ? "'" + *v + "'" : std::string("a value that is not a string")) +
                        " is not \"proprietary\" or \"standard\" (each at most once)");
      }
    }
  }
  const toml::node* sensor_node = doc["can"]["output"]["sensor"].node();
  if (sensor_node != nullptr && !standard)
    fail(sensor_node, "can.output.sensor needs messages = [..., \"standard\"]");
  if (standard) {
    if (sensor_node == nullptr) {
      c.sensors = default_slope_sensors(c.name);
    } else {
      const toml::array* list = sensor_node->as_array();
      if (list == nullptr || list->empty() || !list->is_array_of_tables())
        fail(sensor_node, "can.output.sensor must be tables: [[can.output.sensor]]");
      unsigned k = 0;
      for (const toml::node& item : *list) {
        const toml::table& t = *item.as_table();
        ++k;
        SlopeSensorConfig s{4, static_cast<uint8_t>(0xB0 + k), sensor_name(c.name, k), 3};
        const std::string prefix = "can.output.sensor " + std::to_string(k) + ": ";
        const auto integer = [&](const char* key, int64_t lo, int64_t hi) -> std::optional<int64_t> {
          const toml::node* n = t.get(key);
          if (n == nullptr) return std::nullopt;
          const auto v = n->value_exact<int64_t>();
          if (!v || *v < lo || *v > hi)
            fail(n, prefix + key + " must be an integer " + std::to_string(lo) + ".." + std::to_string(hi));
          return v;
        };
        if (const auto v = integer("unit", 2, 4)) s.unit = static_cast<int>(*v);
        if (const auto v = integer("source_address", 0, 253)) s.source = static_cast<uint8_t>(*v);
        if (const auto v = integer("priority", 0, 7)) s.priority = static_cast<uint8_t>(*v);
        if (const toml::node* n = t.get("name")) {
          const auto v = n->value_exact<int64_t>();
          if (!v) fail(n, prefix + "name must be an integer (the 64-bit J1939 NAME)");
          s.name = static_cast<uint64_t>(*v);
        }
        c.sensors.push_back(s);
      }
    }
  }
  try {
    validate_pose_output(c.layout, reference);
    validate_sensors(c, reference);
  } catch (const std::invalid_argument& e) {
    fail(nullptr, std::string("can.output: ") + e.what());
  }
  return c;
}

PoseOutputConfig load_pose_output(const std::filesystem::path& crane_toml, const ReferenceLayout& reference) {
  return parse_pose_output_toml(protocol::read_text_file(crane_toml), crane_toml.string(), reference);
}

CanFrame encode_pose_frame(const ReferenceLayout& layout, const crane::JointState& q, int64_t t_us) {
  CanFrame f;
  f.t_us = t_us;
  f.id = layout.identifier();
  f.extended = true;
  const std::vector<uint8_t> payload = encode_reference_payload(layout, q);
  f.len = static_cast<uint8_t>(payload.size());
  for (size_t i = 0; i < payload.size() && i < f.data.size(); ++i) f.data[i] = payload[i];
  return f;
}

CanFrame address_claim_frame(uint8_t source, uint64_t name, int64_t t_us) {
  CanFrame f = j1939_frame(J1939Id{6, kPgnAddressClaimed, source, kGlobalAddress}, 8, t_us);
  for (size_t i = 0; i < 8; ++i) f.data[i] = static_cast<uint8_t>(name >> (8 * i));  // NAME little-endian
  return f;
}

AddressClaim::Verdict AddressClaim::push(const CanFrame& frame) {
  if (!frame.extended || frame.remote || frame.error || frame.len != 8) return Verdict::kNone;
  const J1939Id id = decode_j1939_id(frame.id);
  if (id.pgn != kPgnAddressClaimed || id.source != source_) return Verdict::kNone;
  uint64_t other = 0;
  for (size_t i = 0; i < 8; ++i) other |= static_cast<uint64_t>(frame.data[i]) << (8 * i);
  if (other == name_) return Verdict::kNone;  // our own claim, echoed
  // J1939-81: the smaller NAME has the higher priority and keeps the address.
  if (other < name_) {
    lost_ = true;
    return Verdict::kWeLose;
  }
  return Verdict::kWeWin;
}

}  // namespace boomsense::can
