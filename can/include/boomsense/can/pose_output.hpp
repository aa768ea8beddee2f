// The estimated pose as a J1939 message on the crane's own bus (issue 15,
// docs/can-output.md), so that a controller or a display on the bus can use
// it. Wire format only: frames out, time as an argument, no sockets.
//
// Layout: like the ECU's reference (INTERFACES section 3): eight bytes, q1,
// q2, q3 int16 LE at 1e-4 rad per bit, q4 uint16 LE at 1 mm per bit; by
// default priority 3, PGN 0xFF11 (proprietary B, the one after the ECU's
// 0xFF10), source address 0xB0. All of it can be changed in the crane TOML:
//   [can.output]          # same keys as [can.reference], plus
//   name = 0x...          # the 64-bit J1939 NAME of the address claim
//
// The ECU's address space is respected: the source address may not be the
// reference's (the ECU's), nor one J1939 reserves (248..253 special tools,
// 254 null, 255 global), nor may the identifier equal the reference's; the
// message must fit one frame (no transport protocol on output). Before its
// first pose message the sender claims its address (Address Claimed, PGN
// 60928); AddressClaim tells when another node with a higher-priority NAME
// claims the same address, after which the sender must go silent (J1939-81:
// a node that is not arbitrary-address-capable cannot move elsewhere).
//
// Beside it (issue 27), or instead of it, the standard messages of
// can/standard_output.hpp: every boom unit as a slope sensor (SSI2, ARI,
// ACCS) from an address of its own. [can.output] chooses:
//   messages = ["proprietary", "standard"]   # default ["proprietary"]
//   [[can.output.sensor]]                    # default: units 4, 3, 2 at 0xB1, 0xB2, 0xB3
//   unit = 4                                 # 2, 3 or 4: the boom unit it reports
//   source_address = 0xB1
//   name = 0x...                             # its own NAME (default: ours with function instance k)
//   priority = 3
#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "boomsense/can/frame.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/crane/joint_state.hpp"

namespace boomsense::can {

inline constexpr uint32_t kPgnAddressClaimed = 0xEE00;  // J1939-81

// One boom unit on the bus as a standard slope sensor (SSI2, ARI, ACCS).
struct SlopeSensorConfig {
  int unit = 4;  // 4: the main boom (segment 2); 3, 2: the outer boom and its telescope (segment 3)
  uint8_t source = 0xB1;
  uint64_t name = 0;
  uint8_t priority = 3;  // J1939-71's default for the three messages
};

// Our NAME with function instance `instance` (bits 35-39), so each sensor
// has its own.
uint64_t sensor_name(uint64_t base, unsigned instance) noexcept;

struct PoseOutputConfig {
  bool proprietary = true;                 // the pose message of `layout`
  std::vector<SlopeSensorConfig> sensors;  // the standard messages (empty: none)
  ReferenceLayout layout;
  // J1939 NAME (J1939-81 4.1.1): identity 0xB05E5, manufacturer code 0
  // (none assigned), function 0xFF (not available), vehicle system 0,
  // industry group 2 (agricultural and forestry equipment), not
  // arbitrary-address-capable. Set your own in [can.output] name.
  uint64_t name = 0x2000'FF00'000B'05E5ULL;
};

PoseOutputConfig default_pose_output();
// The three sensors of `messages = [..., "standard"]` without a sensor table.
std::vector<SlopeSensorConfig> default_slope_sensors(uint64_t base_name);

// Throws std::invalid_argument naming the rule a layout breaks (above).
void validate_pose_output(const ReferenceLayout& output, const ReferenceLayout& reference);
// The sensors' rules: units 2..4, each address once, none the ECU's, the
// proprietary message's (when it is sent) or one J1939 reserves; each NAME
// once; at most 8 sensors. Throws std::invalid_argument.
void validate_sensors(const PoseOutputConfig& config, const ReferenceLayout& reference);
// Every source address the output sends from (the claims it makes).
std::vector<uint8_t> output_addresses(const PoseOutputConfig& config);

// Reads [can.output] of the crane TOML text (defaults when absent) and
// validates it against `reference`. Throws std::runtime_error
// "WHERE: can.output...: reason".
PoseOutputConfig parse_pose_output_toml(std::string_view toml_text, std::string_view where,
                                        const ReferenceLayout& reference);
PoseOutputConfig load_pose_output(const std::filesystem::path& crane_toml, const ReferenceLayout& reference);

// The pose message of joints `q` (rad, m) stamped t_us. Values beyond a
// signal's range are saturated (encode_reference_payload).
CanFrame encode_pose_frame(const ReferenceLayout& layout, const crane::JointState& q, int64_t t_us);

// Address Claimed (PGN 60928, priority 6, to global) of `name` at `source`.
CanFrame address_claim_frame(uint8_t source, uint64_t name, int64_t t_us);

// Watches the bus for Address Claimed messages competing for our address.
class AddressClaim {
 public:
  AddressClaim(uint8_t source, uint64_t name) : source_(source), name_(name) {}
  enum class Verdict : uint8_t { kNone, kWeWin, kWeLose };
  // kWeWin: another node claimed our address with a lower-priority (larger)
  // NAME: re-send our claim. kWeLose: its NAME is smaller: go silent.
  Verdict push(const CanFrame& frame);
  bool lost() const { return lost_; }

 private:
  uint8_t source_;
  uint64_t name_;
  bool lost_ = false;
};

}  // namespace boomsense::can
