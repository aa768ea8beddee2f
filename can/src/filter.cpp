#include "boomsense/can/filter.hpp"

#include "boomsense/can/j1939.hpp"
#include "boomsense/can/transport.hpp"

namespace boomsense::can {

std::vector<CanFilter> reference_filters(const ReferenceLayout& layout) {
  std::vector<CanFilter> filters;
  filters.push_back({layout.identifier(), kExtendedIdMask, true});
  if (layout.length_bytes > kClassicMaxLen) {
    // TP.CM and TP.DT from the reference source to any destination: match
    // EDP/DP/PF (bits 25..16) and the source address (bits 7..0).
    constexpr uint32_t kPfAndSource = 0x03FF00FFu;
    filters.push_back({encode_j1939_id({0, kPgnTpCm, layout.source, 0}), kPfAndSource, true});
    filters.push_back({encode_j1939_id({0, kPgnTpDt, layout.source, 0}), kPfAndSource, true});
  }
  return filters;
}

bool passes(const std::vector<CanFilter>& filters, const CanFrame& frame) noexcept {
  if (filters.empty()) return true;
  for (const CanFilter& f : filters)
    if (f.extended == frame.extended && (frame.id & f.mask) == (f.id & f.mask)) return true;
  return false;
}

}  // namespace boomsense::can
