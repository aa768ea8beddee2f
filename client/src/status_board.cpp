#include "boomsense/client/status_board.hpp"

#include <fmt/format.h>

#include "boomsense/protocol/frame.hpp"

namespace boomsense::client {

std::vector<UnitEntry> unit_entries(const crane::CraneConfig& config) {
  std::vector<UnitEntry> out;
  for (const auto& [unit, serial] : config.serial_by_unit) out.push_back({unit, serial});
  return out;  // std::map: already by unit number
}

StatusBoard::StatusBoard(size_t server_count, std::vector<UnitEntry> units)
    : units_(std::move(units)), latest_(units_.empty() ? server_count : units_.size()) {}

void StatusBoard::record(size_t server_index, uint32_t serial, int16_t temp_raw, int64_t recv_mono_us) {
  size_t slot = server_index;
  if (!units_.empty()) {
    slot = latest_.size();
    for (size_t i = 0; i < units_.size(); ++i) {
      if (units_[i].serial == serial) slot = i;
    }
    if (slot == latest_.size()) {
      ++unknown_serial_frames_;
      return;
    }
  }
  if (slot >= latest_.size()) return;
  latest_[slot] = Latest{true, temp_raw, recv_mono_us};
}

std::string StatusBoard::line(int64_t now_mono_us, const std::vector<ServerCounts>& counts) const {
  std::string out;
  for (size_t i = 0; i < latest_.size(); ++i) {
    const int unit = units_.empty() ? static_cast<int>(i + 1) : units_[i].unit;
    if (i) out += "  ";
    const Latest& l = latest_[i];
    if (l.seen && now_mono_us - l.mono_us <= kStaleAfter_us) {
      out += fmt::format("{}: {:.2f} C", unit, protocol::temp_raw_to_degC(l.temp_raw));
    } else {
      out += fmt::format("{}: --Error--", unit);
    }
  }
  uint64_t dup = 0, foreign = 0, bad = 0, suspect = 0;
  out += "  | lost";
  for (const auto& c : counts) {
    out += fmt::format(" {}", c.lost);
    dup += c.duplicates;
    foreign += c.foreign;
    bad += c.malformed;
    suspect += c.suspect;
  }
  out += fmt::format(" | dup {} | foreign {} | bad {}", dup, foreign, bad);
  if (suspect) out += fmt::format(" | suspect {}", suspect);
  if (unknown_serial_frames_) out += fmt::format(" | unknown serial {}", unknown_serial_frames_);
  return out;
}

}  // namespace boomsense::client
