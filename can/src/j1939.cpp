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

}  // namespace boomsense::can
