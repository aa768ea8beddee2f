// Receive filters for the reference: what a CAN adapter (the kernel's
// CAN_RAW filter, struct can_filter) must let through for the reference
// decoder, and the same test in userspace. Pure functions, no sockets.
#pragma once

#include <cstdint>
#include <vector>

#include "boomsense/can/frame.hpp"
#include "boomsense/can/reference.hpp"

namespace boomsense::can {

// A frame passes when (frame id & mask) == (id & mask), comparing the
// extended flag too.
struct CanFilter {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool extended = true;
  friend bool operator==(const CanFilter&, const CanFilter&) = default;
};

// Filters that let through exactly what the reference decoder needs: the
// reference identifier and, for a layout longer than 8 bytes, the transport
// frames (TP.CM, TP.DT) from the reference's source address.
std::vector<CanFilter> reference_filters(const ReferenceLayout& layout);

// Userspace equivalent of the kernel filter test (tests, logs). An empty
// list passes everything. Cannot fail.
bool passes(const std::vector<CanFilter>& filters, const CanFrame& frame) noexcept;

}  // namespace boomsense::can
