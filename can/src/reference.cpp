#include "boomsense/can/reference.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "boomsense/can/j1939.hpp"
#include "boomsense/protocol/files.hpp"

namespace boomsense::can {
namespace {

const SignalLayout* signals(const ReferenceLayout& l, size_t i) {
  switch (i) {
    case 0: return &l.q1_rad;
    case 1: return &l.q2_rad;
    case 2: return &l.q3_rad;
    default: return &l.q4_m;
  }
}
constexpr const char* kSignalNames[4] = {"q1", "q2", "q3", "q4"};

double decode_signal(const SignalLayout& s, const uint8_t* data) {
  uint32_t raw = 0;
  for (size_t b = 0; b < s.width_bytes; ++b) raw |= static_cast<uint32_t>(data[s.start_byte + b]) << (8 * b);
  double value = 0.0;
  if (s.is_signed) {
    const unsigned bits = 8u * s.width_bytes;
    int64_t v = static_cast<int64_t>(raw);
    if (bits < 64 && (raw >> (bits - 1)) != 0) v -= int64_t{1} << bits;
    value = static_cast<double>(v);
  } else {
    value = static_cast<double>(raw);
  }
  return value * s.scale + s.offset;
}

void encode_signal(const SignalLayout& s, double value, std::vector<uint8_t>& out) {
  const unsigned bits = 8u * s.width_bytes;
  const double lo = s.is_signed ? -std::ldexp(1.0, static_cast<int>(bits) - 1) : 0.0;
  const double hi =
      s.is_signed ? std::ldexp(1.0, static_cast<int>(bits) - 1) - 1.0 : std::ldexp(1.0, static_cast<int>(bits)) - 1.0;
  const double counts = std::clamp(std::round((value - s.offset) / s.scale), lo, hi);
  const auto raw = static_cast<uint32_t>(static_cast<int64_t>(counts));
  for (size_t b = 0; b < s.width_bytes; ++b) out[s.start_byte + b] = static_cast<uint8_t>((raw >> (8 * b)) & 0xFF);
}

}  // namespace

uint32_t ReferenceLayout::identifier() const noexcept {
  return encode_j1939_id(J1939Id{priority, pgn, source, kGlobalAddress});
}

void validate(const ReferenceLayout& layout) {
  if (layout.priority > 7) throw std::invalid_argument("priority " + std::to_string(layout.priority) + " is not 0..7");
  if (layout.pgn > kPgnMask) throw std::invalid_argument("pgn is wider than 18 bits");
  if (is_pdu1(layout.pgn) && (layout.pgn & 0xFF) != 0)
    throw std::invalid_argument("pgn of PDU1 format (PF < 240) must have its low byte zero");
  if (layout.length_bytes == 0 || layout.length_bytes > kTpMaxBytes)
    throw std::invalid_argument("length must be 1..1785 bytes");
  for (size_t i = 0; i < 4; ++i) {
    const SignalLayout& s = *signals(layout, i);
    if (!s.present) continue;
    if (s.width_bytes != 1 && s.width_bytes != 2 && s.width_bytes != 4)
      throw std::invalid_argument(std::string(kSignalNames[i]) + ".width must be 1, 2 or 4 bytes");
    if (static_cast<size_t>(s.start_byte) + s.width_bytes > layout.length_bytes)
      throw std::invalid_argument(std::string(kSignalNames[i]) + " does not fit in the " +
                                  std::to_string(layout.length_bytes) + "-byte message");
    if (!(s.scale != 0.0) || !std::isfinite(s.scale) || !std::isfinite(s.offset))
      throw std::invalid_argument(std::string(kSignalNames[i]) + ".scale must be finite and non-zero");
  }
  // Two signals in the same bytes: one would be read as the other.
  for (size_t i = 0; i < 4; ++i) {
    const SignalLayout& a = *signals(layout, i);
    if (!a.present) continue;
    for (size_t j = i + 1; j < 4; ++j) {
      const SignalLayout& b = *signals(layout, j);
      if (!b.present) continue;
      const unsigned a_end = a.start_byte + a.width_bytes, b_end = b.start_byte + b.width_bytes;
      if (a.start_byte < b_end && b.start_byte < a_end)
        throw std::invalid_argument(std::string(kSignalNames[j]) + " (bytes " + std::to_string(b.start_byte) + ".." +
                                    std::to_string(b_end - 1) + ") overlaps " + kSignalNames[i] + " (bytes " +
                                    std::to_string(a.start_byte) + ".." + std::to_string(a_end - 1) + ")");
    }
  }
}

namespace {

const char* const kLayoutKeys = "priority, pgn, source_address, length, q1, q2, q3, q4";
const char* const kSignalKeys = "start_byte, width, signed, present, scale, offset";

[[noreturn]] void fail_at(const std::string& where, const toml::node& node, const std::string& reason) {
  throw protocol::ParseError(where, node.source().begin.line, reason);
}

bool is_signal_key(std::string_view key) { return key == "q1" || key == "q2" || key == "q3" || key == "q4"; }

// Every key of [can] and of its tables is one this project reads: a typo
// (`sourceaddress`, `[can.outptu]`, `scal`) is an error naming its line, not
// a default taken silently. Checked whichever table the caller reads, so the
// file is refused alike by every program.
void check_can_keys(const toml::table& doc, const std::string& where) {
  const toml::node* can = doc.get("can");
  if (can == nullptr) return;
  const toml::table* t = can->as_table();
  if (t == nullptr) fail_at(where, *can, "can must be a table");
  for (const auto& [k, v] : *t) {
    const std::string key(k.str());
    if (key != "reference" && key != "output")
      fail_at(where, v, "unknown key 'can." + key + "' (reference, output)");
    const toml::table* layout = v.as_table();
    if (layout == nullptr) fail_at(where, v, "can." + key + " must be a table");
    const bool output = key == "output";
    for (const auto& [lk, lv] : *layout) {
      const std::string lkey(lk.str());
      const std::string name = "can." + key + "." + lkey;
      if (output && lkey == "sensor") {  // [[can.output.sensor]]: the standard messages' sensors
        const toml::array* list = lv.as_array();
        if (list == nullptr || !list->is_array_of_tables())
          fail_at(where, lv, name + " must be tables: [[can.output.sensor]]");
        for (const toml::node& item : *list)
          for (const auto& [sk, sv] : *item.as_table()) {
            const std::string skey(sk.str());
            if (skey != "unit" && skey != "source_address" && skey != "name" && skey != "priority")
              fail_at(where, sv, "unknown key '" + name + "." + skey + "' (unit, source_address, name, priority)");
          }
        continue;
      }
      if (is_signal_key(lkey)) {
        const toml::table* sig = lv.as_table();
        if (sig == nullptr) fail_at(where, lv, name + " must be a table");
        for (const auto& [sk, sv] : *sig) {
          const std::string skey(sk.str());
          if (skey != "start_byte" && skey != "width" && skey != "signed" && skey != "present" && skey != "scale" &&
              skey != "offset")
            fail_at(where, sv, "unknown key '" + name + "." + skey + "' (" + kSignalKeys + ")");
        }
      } else if (lkey != "priority" && lkey != "pgn" && lkey != "source_address" && lkey != "length" &&
                 !(output && (lkey == "name" || lkey == "messages"))) {
        fail_at(where, lv,
                "unknown key '" + name + "' (" + kLayoutKeys + (output ? ", name, messages, sensor" : "") + ")");
      }
    }
  }
}

}  // namespace

ReferenceLayout parse_layout_table(std::string_view toml_text, std::string_view where, std::string_view table,
                                   const ReferenceLayout& defaults) {
  const std::string w(where);
  toml::table doc;
  try {
    doc = toml::parse(toml_text, w);
  } catch (const toml::parse_error& e) {
    throw protocol::ParseError(w, e.source().begin.line, std::string(e.description()));
  }
  check_can_keys(doc, w);
  ReferenceLayout layout = defaults;
  const std::string name = "can." + std::string(table);
  const toml::table* ref = doc["can"][table].as_table();
  if (ref == nullptr) return layout;
  const auto integer = [&](const toml::table& t, const char* key, int64_t lo, int64_t hi, auto& target,
                           const std::string& prefix) {
    const toml::node* n = t.get(key);
    if (n == nullptr) return;
    const auto v = n->value_exact<int64_t>();
    if (!v || *v < lo || *v > hi)
      fail_at(w, *n,
              name + "." + prefix + key + " must be an integer " + std::to_string(lo) + ".." + std::to_string(hi));
    target = static_cast<std::remove_reference_t<decltype(target)>>(*v);
  };
  integer(*ref, "priority", 0, 7, layout.priority, "");
  integer(*ref, "pgn", 0, kPgnMask, layout.pgn, "");
  integer(*ref, "source_address", 0, 253, layout.source, "");
  integer(*ref, "length", 1, static_cast<int64_t>(kTpMaxBytes), layout.length_bytes, "");
  if (is_network_management_pgn(layout.pgn)) {
    char text[64];
    std::snprintf(text, sizeof text, "%s.pgn 0x%04X", name.c_str(), static_cast<unsigned>(layout.pgn));
    const toml::node* n = ref->get("pgn");
    fail_at(w, n != nullptr ? *n : static_cast<const toml::node&>(*ref),
            std::string(text) +
                " is a J1939 network-management or transport PGN (acknowledgement, request, transport protocol, "
                "address claim): not a pose message");
  }
  SignalLayout* sigs[4] = {&layout.q1_rad, &layout.q2_rad, &layout.q3_rad, &layout.q4_m};
  const toml::node* sig_nodes[4] = {};
  for (size_t i = 0; i < 4; ++i) {
    const toml::table* st = (*ref)[kSignalNames[i]].as_table();
    if (st == nullptr) continue;
    sig_nodes[i] = st;
    const std::string prefix = std::string(kSignalNames[i]) + ".";
    SignalLayout& s = *sigs[i];
    integer(*st, "start_byte", 0, static_cast<int64_t>(kTpMaxBytes) - 1, s.start_byte, prefix);
    integer(*st, "width", 1, 4, s.width_bytes, prefix);
    const auto boolean = [&](const char* key, bool& target) {
      if (const toml::node* n = st->get(key)) {
        const auto v = n->value<bool>();
        if (!v) fail_at(w, *n, name + "." + prefix + key + " must be true or false");
        target = *v;
      }
    };
    boolean("signed", s.is_signed);
    boolean("present", s.present);
    const auto real = [&](const char* key, double& target) {
      if (const toml::node* n = st->get(key)) {
        const auto v = n->value<double>();  // integers convert too
        if (!v || !std::isfinite(*v)) fail_at(w, *n, name + "." + prefix + key + " must be a finite number");
        target = *v;
      }
    };
    real("scale", s.scale);
    real("offset", s.offset);
  }
  try {
    validate(layout);
  } catch (const std::invalid_argument& e) {
    // The line of a signal the rule names (the first one it names, else
    // another it names), else the table's.
    const std::string_view what = e.what();
    const toml::node* at = nullptr;
    for (size_t i = 0; i < 4; ++i)
      if (sig_nodes[i] != nullptr && what.rfind(kSignalNames[i], 0) == 0) at = sig_nodes[i];
    for (size_t i = 0; i < 4 && at == nullptr; ++i)
      if (sig_nodes[i] != nullptr && what.find(std::string(kSignalNames[i]) + " (") != std::string_view::npos)
        at = sig_nodes[i];
    if (at == nullptr) at = ref;
    fail_at(w, *at, name + ": " + e.what());
  }
  return layout;
}

ReferenceLayout parse_reference_layout_toml(std::string_view toml_text, std::string_view where) {
  return parse_layout_table(toml_text, where, "reference", ReferenceLayout{});
}

ReferenceLayout load_reference_layout(const std::filesystem::path& crane_toml) {
  return parse_reference_layout_toml(protocol::read_text_file(crane_toml), crane_toml.string());
}

std::optional<crane::JointReference> decode_reference_payload(const ReferenceLayout& layout, const uint8_t* data,
                                                              size_t len, int64_t t_us) {
  if (len < layout.length_bytes) return std::nullopt;
  crane::JointReference r;
  r.t_s = static_cast<double>(t_us) * 1e-6;
  double* out[4] = {&r.q.q1_rad, &r.q.q2_rad, &r.q.q3_rad, &r.q.q4_m};
  for (size_t i = 0; i < 4; ++i) {
    const SignalLayout& sig = *signals(layout, i);
    // A signal outside the received bytes cannot happen after validate(); the
    // check keeps an unvalidated layout from reading out of bounds.
    if (!sig.present || static_cast<size_t>(sig.start_byte) + sig.width_bytes > len) {
      *out[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    *out[i] = decode_signal(sig, data);
  }
  return r;
}

std::vector<uint8_t> encode_reference_payload(const ReferenceLayout& layout, const crane::JointState& q) {
  std::vector<uint8_t> out(layout.length_bytes, 0xFF);
  const double values[4] = {q.q1_rad, q.q2_rad, q.q3_rad, q.q4_m};
  for (size_t i = 0; i < 4; ++i) {
    const SignalLayout& sig = *signals(layout, i);
    if (sig.present && static_cast<size_t>(sig.start_byte) + sig.width_bytes <= out.size())
      encode_signal(sig, values[i], out);
  }
  return out;
}

ReferenceDecoder::ReferenceDecoder(ReferenceLayout layout, TransportParams transport)
    : layout_(layout), identifier_(layout.identifier()), transport_(transport) {
  validate(layout_);
}

std::optional<crane::JointReference> ReferenceDecoder::push(const CanFrame& frame, std::vector<CanFrame>* to_send) {
  ++stats_.frames;
  if (frame.extended && !frame.remote && !frame.error && frame.id == identifier_) {
    if (frame.len < layout_.length_bytes) {
      ++stats_.wrong_length;
      return std::nullopt;
    }
    ++stats_.matched;
    return decode_reference_payload(layout_, frame.data.data(), frame.len, frame.t_us);
  }
  if (layout_.length_bytes > kClassicMaxLen) {
    tp_out_.clear();
    if (transport_.push(frame, tp_out_)) {
      stats_.transport_issues += tp_out_.issues.size();
      if (to_send != nullptr) to_send->insert(to_send->end(), tp_out_.to_send.begin(), tp_out_.to_send.end());
      std::optional<crane::JointReference> result;
      for (const TransportMessage& m : tp_out_.messages) {
        if (m.pgn != layout_.pgn || m.source != layout_.source) continue;
        if (m.data.size() < layout_.length_bytes) {
          ++stats_.wrong_length;
          continue;
        }
        ++stats_.matched;
        result = decode_reference_payload(layout_, m.data.data(), m.data.size(), m.t_us);
      }
      return result;
    }
  }
  ++stats_.ignored;
  return std::nullopt;
}

ReferenceLog load_reference_log(const std::filesystem::path& path, const ReferenceLayout& layout,
                                CandumpBadLine policy) {
  CandumpReader reader(path, policy);
  ReferenceDecoder decoder(layout);
  ReferenceLog log;
  std::vector<crane::JointReference> samples;
  double last_t_s = -std::numeric_limits<double>::infinity();
  while (auto record = reader.next()) {
    if (auto sample = decoder.push(record->frame)) {
      if (sample->t_s < last_t_s) ++log.out_of_order;
      last_t_s = std::max(last_t_s, sample->t_s);
      samples.push_back(*sample);
    }
  }
  log.stats = decoder.stats();
  log.lines_bad = reader.bad_lines();
  log.first_bad_line = reader.first_bad_line();
  if (samples.empty()) {
    char id[16];
    std::snprintf(id, sizeof id, "0x%08X", layout.identifier());
    throw std::runtime_error(
        path.string() + ": no reference messages (identifier " + id + ") among " + std::to_string(reader.frames()) +
        " CAN frames" + (reader.bad_lines() > 0 ? " and " + std::to_string(reader.bad_lines()) + " bad lines" : ""));
  }
  // Time order for interpolation; a sample at the instant of another (a line
  // logged twice, or two values at one time) is dropped and counted.
  const size_t decoded = samples.size();
  log.series = crane::JointReferenceSeries(std::move(samples));
  log.duplicates = static_cast<uint64_t>(decoded - log.series.size());
  return log;
}

}  // namespace boomsense::can
