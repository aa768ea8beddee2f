#include "boomsense/live/sparkplug_payload.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "boomsense/crane/config.hpp"
#include "sparkplug_b.pb.h"

namespace boomsense::live::sparkplug {

namespace pb = boomsense::sparkplug;

namespace {

double fin(double x) { return std::isfinite(x) ? x : 0.0; }

void set_value(pb::Payload::Metric& m, const Metric& in) {
  struct Visitor {
    pb::Payload::Metric& m;
    DataType type;
    void operator()(std::monostate) const { m.set_is_null(true); }
    void operator()(bool b) const { m.set_boolean_value(b); }
    void operator()(int64_t v) const {
      // Sparkplug: signed types up to 32 bits in int_value (two's complement), 64 in long_value.
      if (type == DataType::kInt32)
        m.set_int_value(static_cast<uint32_t>(static_cast<int32_t>(v)));
      else
        m.set_long_value(static_cast<uint64_t>(v));
    }
    void operator()(uint64_t v) const {
      if (type == DataType::kUInt32)
        m.set_int_value(static_cast<uint32_t>(v));
      else
        m.set_long_value(v);
    }
    void operator()(double d) const { m.set_double_value(d); }
    void operator()(const std::string& s) const { m.set_string_value(s); }
  };
  std::visit(Visitor{m, in.type}, in.value);
}

}  // namespace

std::string encode(uint64_t timestamp_ms, std::optional<uint64_t> seq, const std::vector<Metric>& metrics,
                   bool with_units) {
  pb::Payload p;
  p.set_timestamp(timestamp_ms);
  if (seq) p.set_seq(*seq);
  for (const Metric& in : metrics) {
    pb::Payload::Metric* m = p.add_metrics();
    m->set_name(in.name);
    m->set_datatype(static_cast<uint32_t>(in.type));
    m->set_timestamp(in.timestamp_ms != 0 ? in.timestamp_ms : timestamp_ms);
    set_value(*m, in);
    if (with_units && !in.unit.empty()) {
      pb::Payload::PropertySet* props = m->mutable_properties();
      props->add_keys("engUnit");
      pb::Payload::PropertyValue* v = props->add_values();
      v->set_type(static_cast<uint32_t>(DataType::kString));
      v->set_string_value(in.unit);
    }
  }
  return p.SerializeAsString();
}

std::optional<Decoded> decode(std::string_view bytes, std::string* why) {
  pb::Payload p;
  if (bytes.size() > static_cast<size_t>(INT32_MAX) ||
      !p.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    if (why) *why = "not a Sparkplug B payload (protobuf)";
    return std::nullopt;
  }
  Decoded d;
  if (p.has_timestamp()) d.timestamp_ms = p.timestamp();
  if (p.has_seq()) d.seq = p.seq();
  for (const pb::Payload::Metric& m : p.metrics()) {
    Metric out;
    out.name = m.name();
    out.type = static_cast<DataType>(m.datatype());
    out.timestamp_ms = m.timestamp();
    switch (m.value_case()) {
      case pb::Payload::Metric::kIntValue: out.value = static_cast<uint64_t>(m.int_value()); break;
      case pb::Payload::Metric::kLongValue: out.value = m.long_value(); break;
      case pb::Payload::Metric::kFloatValue: out.value = static_cast<double>(m.float_value()); break;
      case pb::Payload::Metric::kDoubleValue: out.value = m.double_value(); break;
      case pb::Payload::Metric::kBooleanValue: out.value = m.boolean_value(); break;
      case pb::Payload::Metric::kStringValue: out.value = m.string_value(); break;
      default: break;  // null, bytes or a kind this client does not read
    }
    if (m.has_properties()) {
      const auto& props = m.properties();
      for (int i = 0; i < props.keys_size() && i < props.values_size(); ++i)
        if (props.keys(i) == "engUnit" && props.values(i).value_case() == pb::Payload::PropertyValue::kStringValue)
          out.unit = props.values(i).string_value();
    }
    d.metrics.push_back(std::move(out));
  }
  return d;
}

bool asks_rebirth(const Decoded& command) {
  for (const Metric& m : command.metrics)
    if (m.name == "Node Control/Rebirth") {
      if (const bool* b = std::get_if<bool>(&m.value)) return *b;
    }
  return false;
}

std::optional<HostState> parse_state(std::string_view payload) {
  const nlohmann::json j = nlohmann::json::parse(payload, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return std::nullopt;
  const auto online = j.find("online");
  const auto ts = j.find("timestamp");
  if (online == j.end() || !online->is_boolean()) return std::nullopt;
  HostState s;
  s.online = online->get<bool>();
  if (ts != j.end() && ts->is_number_unsigned()) s.timestamp_ms = ts->get<uint64_t>();
  return s;
}

std::string id_problem(std::string_view id) { return crane::crane_id_problem(id); }

std::string topic(std::string_view group, std::string_view type, std::string_view edge_node, std::string_view device) {
  std::string t = "spBv1.0/";
  t += group;
  t += '/';
  t += type;
  t += '/';
  t += edge_node;
  if (!device.empty()) {
    t += '/';
    t += device;
  }
  return t;
}

std::string state_topic(std::string_view host_id) { return "spBv1.0/STATE/" + std::string(host_id); }

std::vector<Metric> node_birth_metrics(uint64_t bd_seq, std::string_view crane_id) {
  return {Metric{"bdSeq", DataType::kInt64, static_cast<int64_t>(bd_seq), "", 0},
          Metric{"Node Control/Rebirth", DataType::kBoolean, false, "", 0},
          Metric{"Properties/Software", DataType::kString, std::string("boomsense-client"), "", 0},
          Metric{"Properties/Crane Id", DataType::kString, std::string(crane_id), "", 0}};
}

std::vector<Metric> ndeath_metrics(uint64_t bd_seq) {
  return {Metric{"bdSeq", DataType::kInt64, static_cast<int64_t>(bd_seq), "", 0}};
}

std::vector<Metric> boom_pose_metrics(const Snapshot& s) {
  const PoseEstimate& e = s.estimate;
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const auto num = [&](double x) -> Value {
    if (!e.valid) return std::monostate{};
    return fin(x);
  };
  const uint64_t t_ms = e.valid ? static_cast<uint64_t>(std::llround(e.t_s * 1e3)) : 0;
  const auto word = [&](JointQuality q) -> Value {
    if (!e.valid) return std::monostate{};
    return std::string(to_string(q));
  };
  return {Metric{"Pose/q1 slew", DataType::kDouble, num(e.q.q1_rad / kDeg), "deg", t_ms},
          Metric{"Pose/q2 lift", DataType::kDouble, num(e.q.q2_rad / kDeg), "deg", t_ms},
          Metric{"Pose/q3 transfer", DataType::kDouble, num(e.q.q3_rad / kDeg), "deg", t_ms},
          Metric{"Pose/q4 extension", DataType::kDouble, num(e.q.q4_m), "m", t_ms},
          Metric{"Pose/slew rate", DataType::kDouble, num(e.q1_rate_radps / kDeg), "deg/s", t_ms},
          Metric{"Pose/tool x", DataType::kDouble, num(e.tool_m.x()), "m", t_ms},
          Metric{"Pose/tool y", DataType::kDouble, num(e.tool_m.y()), "m", t_ms},
          Metric{"Pose/tool z", DataType::kDouble, num(e.tool_m.z()), "m", t_ms},
          Metric{"Pose/still", DataType::kBoolean, e.valid ? Value{e.still} : Value{}, "", t_ms},
          Metric{"Quality/q1", DataType::kString, word(e.quality.q1), "", t_ms},
          Metric{"Quality/q2", DataType::kString, word(e.quality.q2), "", t_ms},
          Metric{"Quality/q3", DataType::kString, word(e.quality.q3), "", t_ms},
          Metric{"Quality/q4", DataType::kString, word(e.quality.q4), "", t_ms}};
}

std::vector<Metric> boom_impact_metrics(const ImpactEstimate* r) {
  const auto v = [&](auto x) -> Value {
    if (r == nullptr) return std::monostate{};
    return x;
  };
  const uint64_t t_ms = r != nullptr ? static_cast<uint64_t>(std::llround(r->t_s * 1e3)) : 0;
  const ImpactEstimate z{};
  const ImpactEstimate& i = r != nullptr ? *r : z;
  return {Metric{"Impact/id", DataType::kUInt64, v(i.id), "", t_ms},
          Metric{"Impact/span", DataType::kInt32, v(static_cast<int64_t>(i.span)), "", t_ms},
          Metric{"Impact/position", DataType::kDouble, v(fin(i.position)), "", t_ms},
          Metric{"Impact/x", DataType::kDouble, v(fin(i.at_m.x())), "m", t_ms},
          Metric{"Impact/y", DataType::kDouble, v(fin(i.at_m.y())), "m", t_ms},
          Metric{"Impact/z", DataType::kDouble, v(fin(i.at_m.z())), "m", t_ms},
          Metric{"Impact/magnitude", DataType::kDouble, v(fin(i.magnitude_mps2)), "m/s^2", t_ms},
          Metric{"Impact/primary unit", DataType::kInt32, v(static_cast<int64_t>(i.primary_unit)), "", t_ms},
          Metric{"Impact/units detected", DataType::kInt32, v(static_cast<int64_t>(i.units_detected)), "", t_ms},
          Metric{"Impact/fit cost", DataType::kDouble, v(fin(i.fit_cost)), "", t_ms}};
}

std::vector<Metric> unit_metrics(const UnitStatus& u) {
  return {Metric{"serial", DataType::kUInt32, static_cast<uint64_t>(u.serial), "", 0},
          Metric{"seen", DataType::kBoolean, u.seen, "", 0},
          Metric{"stale", DataType::kBoolean, u.stale, "", 0},
          Metric{"frames", DataType::kUInt64, u.frames, "", 0},
          Metric{"rate", DataType::kDouble, fin(u.rate_hz), "Hz", 0},
          Metric{"lost", DataType::kUInt64, u.lost, "", 0},
          Metric{"temperature", DataType::kDouble, fin(u.temp_degC), "degC", 0},
          Metric{"clock offset", DataType::kDouble, fin(u.clock_offset_s), "s", 0},
          Metric{"drift", DataType::kDouble, fin(u.drift_ppm), "ppm", 0},
          Metric{"at rest", DataType::kBoolean, u.at_rest, "", 0}};
}

}  // namespace boomsense::live::sparkplug
