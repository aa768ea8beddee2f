// One CAN frame as the reference code sees it, whatever its source (candump
// log, SocketCAN). Classic CAN 2.0 (11- or 29-bit identifier, up to 8 bytes)
// and CAN FD (up to 64 bytes).
#pragma once

#include <array>
#include <cstdint>

namespace boomsense::can {

inline constexpr uint32_t kStandardIdMask = 0x7FFu;
inline constexpr uint32_t kExtendedIdMask = 0x1FFFFFFFu;
inline constexpr uint8_t kClassicMaxLen = 8;
inline constexpr uint8_t kFdMaxLen = 64;

struct CanFrame {
  int64_t t_us = 0;       // receive time, microseconds since the epoch (log or kernel stamp)
  uint32_t id = 0;        // 11 or 29 bits, no flag bits
  bool extended = false;  // 29-bit identifier (CAN 2.0B)
  bool remote = false;    // remote transmission request (no data)
  bool error = false;     // error frame (id holds the error class bits)
  bool fd = false;        // CAN FD frame
  uint8_t fd_flags = 0;   // CAN FD flags nibble (BRS = 1, ESI = 2)
  uint8_t len = 0;        // data length in bytes (for a remote frame: the requested DLC)
  std::array<uint8_t, kFdMaxLen> data{};

  friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

}  // namespace boomsense::can
