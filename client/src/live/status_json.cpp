#include "status_json.hpp"

namespace boomsense::live::json_edge {

nlohmann::json unit_status(const UnitStatus& u) {
  return {{"unit", u.unit},
          {"serial", u.serial},
          {"seen", u.seen},
          {"stale", u.stale},
          {"frames", u.frames},
          {"rate_hz", fin(u.rate_hz)},
          {"lost", u.lost},
          {"counter_restarts", u.counter_restarts},
          {"temp_degC", fin(u.temp_degC)},
          {"clock_offset_s", fin(u.clock_offset_s)},
          {"clock_offset_change_ms", fin(u.clock_offset_change_s * 1e3)},
          {"drift_ppm", fin(u.drift_ppm)},
          {"path_delay_ms", fin(u.path_delay_s * 1e3)},
          {"at_rest", u.at_rest}};
}

}  // namespace boomsense::live::json_edge
