#include "boomsense/flasher/flash_session.hpp"

#include <cmath>
#include <cstdio>

namespace boomsense::flasher {

std::map<std::string, std::vector<std::string>> shared_serial_numbers(const std::vector<UsbUnit>& units) {
  std::map<std::string, std::vector<std::string>> shared;
  for (const UsbUnit& a : units) {
    if (a.serial_number.empty()) continue;
    for (const UsbUnit& b : units) {
      if (&a != &b && b.serial_number == a.serial_number) shared[a.port_path].push_back(b.port_path);
    }
  }
  return shared;
}

bool Flasher::wait_for(const std::string& port_path, bool bootloader, double timeout_s, UsbUnit* found) {
  const double deadline = clock_.now_s() + timeout_s;
  for (;;) {
    for (const UsbUnit& u : bus_.list()) {
      if (u.port_path == port_path && u.in_bootloader() == bootloader && (bootloader || !u.tty.empty())) {
        if (found != nullptr) *found = u;
        return true;
      }
    }
    if (clock_.now_s() >= deadline) return false;
    clock_.sleep_s(0.1);
  }
}

UnitResult Flasher::flash_unit(const UsbUnit& unit, const FlashImage& image, const ChipSpec& chip,
                               const Progress& progress) {
  UnitResult result{unit.port_path, false, {}};
  const auto fail = [&](const std::string& what) {
    result.message = what;
    return result;
  };
  try {
    if (!unit.in_bootloader()) {
      if (unit.tty.empty()) return fail("no serial port found for the unit (is cdc_acm loaded?)");
      line_.request_bootloader(unit.tty);
      if (!wait_for(unit.port_path, true, options_.bootloader_wait_s, nullptr)) {
        char buf[128];
        std::snprintf(buf, sizeof(buf),
                      "did not enter the HalfKay bootloader within %g s of the 134-baud request on %s",
                      options_.bootloader_wait_s, unit.tty.c_str());
        return fail(buf);
      }
    }
    std::unique_ptr<HalfKayLink> link = bus_.open_halfkay(unit.port_path);
    if (!link) return fail("the HalfKay device disappeared before it could be opened");
    const size_t blocks = plan_blocks(image, chip).size();
    write_image(*link, image, chip, clock_, [&](size_t done, size_t total) {
      if (progress) progress(unit.port_path, done, total);
    });
    link.reset();
    if (!options_.verify) {
      result.ok = true;
      result.message = "wrote " + std::to_string(blocks) + " blocks (not verified)";
      return result;
    }
    UsbUnit back;
    if (!wait_for(unit.port_path, false, options_.come_back_wait_s, &back)) {
      char buf[128];
      std::snprintf(buf, sizeof(buf), "wrote %zu blocks but the unit did not come back as a serial port within %g s",
                    blocks, options_.come_back_wait_s);
      return fail(buf);
    }
    const size_t frames = line_.count_valid_frames(back.tty, options_.verify_s);
    const auto min_frames = static_cast<size_t>(std::ceil(options_.min_frame_rate_hz * options_.verify_s));
    if (frames < min_frames) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "came back on %s but sent %zu valid frames in %.1f s (expected >= %zu)",
                    back.tty.c_str(), frames, options_.verify_s, min_frames);
      return fail(buf);
    }
    char buf[160];
    std::snprintf(buf, sizeof(buf), "wrote %zu blocks, back on %s, %zu valid frames in %.1f s", blocks,
                  back.tty.c_str(), frames, options_.verify_s);
    result.ok = true;
    result.message = buf;
    return result;
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}

}  // namespace boomsense::flasher
