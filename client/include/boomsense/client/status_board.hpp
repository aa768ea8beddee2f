// The status line printed every second (design document 3.3.3): each unit's
// latest temperature in deg C, or `--Error--` for a unit with no frame in
// the last second, then the loss counts from sequence gaps.
//
// Units are numbered by the [units] table when one is given (a frame is
// matched by its serial), else by server order (unit i = server i).
// Time is an argument (monotonic microseconds).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "boomsense/crane/config.hpp"

namespace boomsense::client {

// One unit of the crane TOML's [units] table (crane::load_crane_config: the
// one parser of it, keys 1..6).
struct UnitEntry {
  int unit = 0;
  uint32_t serial = 0;
};

// The table's units sorted by number.
std::vector<UnitEntry> unit_entries(const crane::CraneConfig& config);

class StatusBoard {
 public:
  StatusBoard(size_t server_count, std::vector<UnitEntry> units);

  void record(size_t server_index, uint32_t serial, int16_t temp_raw, int64_t recv_mono_us);

  struct ServerCounts {
    uint64_t lost = 0;
    uint64_t duplicates = 0;
    uint64_t foreign = 0;    // datagrams from another source address
    uint64_t malformed = 0;  // bad envelope or bad frame checksum
    uint64_t suspect = 0;    // frames of a sequence jump or session never confirmed (not recorded)
  };
  // e.g. "1: 25.12 C  2: --Error--  3: 24.98 C  | lost 0 0 0 | dup 0 | foreign 0 | bad 0"
  std::string line(int64_t now_mono_us, const std::vector<ServerCounts>& counts) const;

  static constexpr int64_t kStaleAfter_us = 1'000'000;

 private:
  struct Latest {
    bool seen = false;
    int16_t temp_raw = 0;
    int64_t mono_us = 0;
  };
  std::vector<UnitEntry> units_;
  std::vector<Latest> latest_;  // per unit (table) or per server (no table)
  uint64_t unknown_serial_frames_ = 0;
};

}  // namespace boomsense::client
