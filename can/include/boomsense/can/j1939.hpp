// SAE J1939 / ISO 11783 29-bit identifiers (J1939-21, ISO 11783-3):
//   bits 28-26 priority, 25 extended data page, 24 data page,
//   23-16 PDU format (PF), 15-8 PDU specific (PS), 7-0 source address.
// PF < 240 (PDU1): PS is the destination address and not part of the PGN.
// PF >= 240 (PDU2): PS is the group extension, part of the PGN; broadcast.
#pragma once

#include <cstdint>

#include "boomsense/can/frame.hpp"

namespace boomsense::can {

inline constexpr uint8_t kGlobalAddress = 0xFF;
inline constexpr uint32_t kPgnMask = 0x3FFFFu;  // 18 bits

struct J1939Id {
  uint8_t priority = 6;                  // 0 (highest) .. 7
  uint32_t pgn = 0;                      // 18 bits; PS byte zero for PDU1
  uint8_t source = 0;                    // source address
  uint8_t destination = kGlobalAddress;  // PDU1 only; kGlobalAddress for PDU2

  friend bool operator==(const J1939Id&, const J1939Id&) = default;
};

// True when the PGN's PDU format byte is below 240 (destination-specific).
constexpr bool is_pdu1(uint32_t pgn) noexcept { return ((pgn >> 8) & 0xFFu) < 240u; }

// PGNs of the network itself, never a message of ours or the ECU's to carry
// joints: Acknowledgement 0xE800, Request 0xEA00, TP.DT 0xEB00, TP.CM 0xEC00,
// Address Claimed 0xEE00, Commanded Address 0xFED8 (J1939-21, -81).
bool is_network_management_pgn(uint32_t pgn) noexcept;

// Cannot fail: every 29-bit value is a J1939 identifier (bits above 28 ignored).
J1939Id decode_j1939_id(uint32_t id29) noexcept;

// Inverse of decode_j1939_id for PGNs as decoded (PDU1 PGN with PS = 0).
// For a PDU1 PGN the destination fills the PS byte; for PDU2 it is ignored.
uint32_t encode_j1939_id(const J1939Id& id) noexcept;

// The frames this library sends: extended, `len` data bytes (zero), `id`'s identifier.
CanFrame j1939_frame(const J1939Id& id, uint8_t len, int64_t t_us) noexcept;

// A PGN where requests, acknowledgements and transport messages carry it:
// three bytes from `at`, least significant first (J1939-21). put_pgn writes
// its 18 bits; get_pgn reads all 24, for the caller to check against kPgnMask.
void put_pgn(uint8_t* at, uint32_t pgn) noexcept;
uint32_t get_pgn(const uint8_t* at) noexcept;

}  // namespace boomsense::can
