#include "boomsense/can/j1939.hpp"

namespace boomsense::can {

J1939Id decode_j1939_id(uint32_t id29) noexcept {
  J1939Id id;
  id.priority = static_cast<uint8_t>((id29 >> 26) & 0x7u);
  id.source = static_cast<uint8_t>(id29 & 0xFFu);
  const uint32_t pdu = (id29 >> 8) & kPgnMask;  // EDP, DP, PF, PS
  if (is_pdu1(pdu)) {
    id.pgn = pdu & ~0xFFu;
    id.destination = static_cast<uint8_t>(pdu & 0xFFu);
  } else {
    id.pgn = pdu;
    id.destination = kGlobalAddress;
  }
  return id;
}

uint32_t encode_j1939_id(const J1939Id& id) noexcept {
  uint32_t pdu = id.pgn & kPgnMask;
  if (is_pdu1(pdu)) pdu = (pdu & ~0xFFu) | id.destination;
  return (static_cast<uint32_t>(id.priority & 0x7u) << 26) | (pdu << 8) | id.source;
}

CanFrame j1939_frame(const J1939Id& id, uint8_t len, int64_t t_us) noexcept {
  CanFrame f;
  f.t_us = t_us;
  f.id = encode_j1939_id(id);
  f.extended = true;
  f.len = len;
  return f;
}

void put_pgn(uint8_t* at, uint32_t pgn) noexcept {
  at[0] = static_cast<uint8_t>(pgn & 0xFFu);
  at[1] = static_cast<uint8_t>((pgn >> 8) & 0xFFu);
  at[2] = static_cast<uint8_t>((pgn >> 16) & 0x03u);
}

uint32_t get_pgn(const uint8_t* at) noexcept {
  return static_cast<uint32_t>(at[0]) | (static_cast<uint32_t>(at[1]) << 8) | (static_cast<uint32_t>(at[2]) << 16);
}

bool is_network_management_pgn(uint32_t pgn) noexcept {
  const uint32_t pf = (pgn >> 8) & 0xFFu;
  // J1939-21/-81: Acknowledgement (0xE800), Request (0xEA00), TP.DT
  // (0xEB00), TP.CM (0xEC00), Address Claimed / Cannot Claim (0xEE00), and
  // Commanded Address (0xFED8).
  if ((pgn & kPgnMask) == 0xFED8) return true;
  if ((pgn & 0x30000u) != 0) return false;  // the data pages above page 0 hold none of them
  return pf == 0xE8 || pf == 0xEA || pf == 0xEB || pf == 0xEC || pf == 0xEE;
}

}  // namespace boomsense::can
