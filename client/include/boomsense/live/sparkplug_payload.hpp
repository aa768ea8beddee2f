// Sparkplug B 3.0 payloads and topics (issue 27, docs/mqtt.md): what the
// client's edge node publishes, as protobuf bytes of client/proto/
// sparkplug_b.proto (written from the specification), and the two messages it
// reads: a host's NCMD (rebirth) and the primary host's STATE. Pure: no
// sockets, no clock (times in the arguments).
//
// Topics: spBv1.0/<group>/<NBIRTH|NDEATH|NDATA|NCMD>/<edge node>,
// spBv1.0/<group>/<DBIRTH|DDEATH|DDATA|DCMD>/<edge node>/<device>, and
// spBv1.0/STATE/<host id>. The edge node is the crane (its crane id); its
// devices are "boom" (the pose and the impacts) and "unit1".."unit6".
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "boomsense/live/estimate.hpp"

namespace boomsense::live::sparkplug {

// Sparkplug datatypes (specification 6.4.16) the client uses.
enum class DataType : uint32_t {
  kInt32 = 3,
  kInt64 = 4,
  kUInt32 = 7,
  kUInt64 = 8,
  kDouble = 10,
  kBoolean = 11,
  kString = 12,
  kDateTime = 13,
};

using Value = std::variant<std::monostate, bool, int64_t, uint64_t, double, std::string>;

struct Metric {
  std::string name;
  DataType type = DataType::kDouble;
  Value value;              // monostate: is_null
  std::string unit;         // the engUnit property (births only), empty: none
  uint64_t timestamp_ms = 0;  // 0: the payload's
};

// Encodes a payload: `seq` absent for NDEATH; units (the "engUnit"
// property, a String) only where `with_units` (births).
std::string encode(uint64_t timestamp_ms, std::optional<uint64_t> seq, const std::vector<Metric>& metrics,
                   bool with_units);

// A decoded payload (hosts' commands; the fuzz target's subject).
struct Decoded {
  std::optional<uint64_t> timestamp_ms, seq;
  std::vector<Metric> metrics;  // unit taken from the engUnit property when present
};
// nullopt, with `why`, when the bytes are no Sparkplug B payload.
std::optional<Decoded> decode(std::string_view bytes, std::string* why = nullptr);

// True when an NCMD payload asks for a rebirth: the metric
// "Node Control/Rebirth" (Boolean) true.
bool asks_rebirth(const Decoded& command);

// The primary host's STATE (3.0: JSON {"online": bool, "timestamp": ms},
// retained). nullopt on anything else.
struct HostState {
  bool online = false;
  uint64_t timestamp_ms = 0;
};
std::optional<HostState> parse_state(std::string_view payload);

// Why `id` cannot be a Sparkplug group, edge node or host id (the crane-id
// rule: 1..64 of A-Z a-z 0-9 . _ -, so no '/', '+' or '#'), or empty.
std::string id_problem(std::string_view id);

std::string topic(std::string_view group, std::string_view type, std::string_view edge_node,
                  std::string_view device = {});
std::string state_topic(std::string_view host_id);

// The metrics of each message, from the output contract (estimate.hpp).
std::vector<Metric> node_birth_metrics(uint64_t bd_seq, std::string_view crane_id);
std::vector<Metric> ndeath_metrics(uint64_t bd_seq);
// The boom device: pose (q1..q4, slew rate, tool, still, quality) and the
// last impact's metrics (null before the first one).
std::vector<Metric> boom_pose_metrics(const Snapshot& s);
std::vector<Metric> boom_impact_metrics(const ImpactEstimate* r);  // nullptr: all null (the birth's)
std::vector<Metric> unit_metrics(const UnitStatus& u);

}  // namespace boomsense::live::sparkplug
