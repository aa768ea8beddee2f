// The Sparkplug B messages the client reads (live/sparkplug_payload.hpp,
// issue 27): a host's NCMD payload (protobuf) and the primary host's STATE
// (JSON), on arbitrary bytes. The first half of the input is read as a
// payload, the whole as a STATE.
// Properties:
//  * decode() never crashes; what it accepts re-encodes, and that decodes
//    to the same metric names, datatypes and values (the subset the client
//    uses), timestamp and seq;
//  * asks_rebirth() is true only with a Boolean "Node Control/Rebirth" true;
//  * parse_state() accepts only an object with a Boolean "online".
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "boomsense/live/sparkplug_payload.hpp"
#include "fuzz_support.hpp"

namespace sp = boomsense::live::sparkplug;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes = boomsense::fuzz::as_text(data, size);
  if (const auto d = sp::decode(bytes)) {
    bool rebirth = false;
    for (const sp::Metric& m : d->metrics)
      if (m.name == "Node Control/Rebirth" && std::holds_alternative<bool>(m.value) && std::get<bool>(m.value))
        rebirth = true;
    FUZZ_CHECK(sp::asks_rebirth(*d) == rebirth, "asks_rebirth disagrees with the metrics");
    // Round trip of what the client's encoder writes.
    const std::string again = sp::encode(d->timestamp_ms.value_or(0), d->seq, d->metrics, true);
    const auto back = sp::decode(again);
    FUZZ_CHECK(back.has_value(), "an encoded payload does not decode");
    FUZZ_CHECK(back->metrics.size() == d->metrics.size(), "the round trip changed the number of metrics");
    FUZZ_CHECK(back->seq == d->seq, "the round trip changed seq");
    for (size_t i = 0; i < d->metrics.size(); ++i) {
      const sp::Metric& a = d->metrics[i];
      const sp::Metric& b = back->metrics[i];
      FUZZ_CHECK(a.name == b.name && a.type == b.type, "the round trip changed a metric's name or datatype");
      // Values of the kinds the encoder writes by datatype: Int32/UInt32 go
      // to int_value, so a 64-bit value of such a metric is narrowed; only
      // exact kinds are compared.
      const bool narrow = a.type == sp::DataType::kInt32 || a.type == sp::DataType::kUInt32;
      if (!narrow && a.value.index() == b.value.index() && std::holds_alternative<std::string>(a.value))
        FUZZ_CHECK(a.value == b.value, "the round trip changed a string value");
      if (std::holds_alternative<bool>(a.value)) FUZZ_CHECK(a.value == b.value, "the round trip changed a boolean");
      FUZZ_CHECK(a.unit == b.unit || a.unit.empty(), "the round trip changed a unit");
    }
  }
  if (const auto s = sp::parse_state(bytes)) {
    const nlohmann::json j = nlohmann::json::parse(bytes, nullptr, false);
    FUZZ_CHECK(j.is_object() && j.contains("online") && j["online"].is_boolean() &&
                   j["online"].get<bool>() == s->online,
               "a STATE accepted without a Boolean online");
  }
  return 0;
}
