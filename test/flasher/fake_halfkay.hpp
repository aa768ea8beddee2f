// A fake HalfKay device that checks every report like the MK20DX256's
// bootloader would need it, busy while erasing and programming, and able to
// vanish or stall mid-write. For the protocol's unit tests only: the libusb
// path runs against the umockdev test bed (test/flasher/umockdev/).
#pragma once

#include <string>
#include <vector>

#include "boomsense/flasher/flash_session.hpp"

namespace boomsense::flasher::testing {

class FakeClock final : public FlashClock {
 public:
  double now_s() override { return t_s; }
  void sleep_s(double s) override { t_s += s; }
  double t_s = 100.0;
};

class FakeHalfKay final : public HalfKayLink {
 public:
  explicit FakeHalfKay(FakeClock& clock) : clock_(clock), flash(kMk20dx256.flash_size, 0x5A) {}

  ReportStatus write_report(const uint8_t* data, size_t size, uint32_t timeout_ms) override {
    ++calls;
    if (vanished || (vanish_after >= 0 && accepted >= vanish_after)) {
      vanished = true;
      return ReportStatus::kGone;
    }
    if (stall_after >= 0 && accepted >= stall_after) {
      clock_.t_s += 0.001;
      return ReportStatus::kStall;
    }
    if (busy_calls_left > 0) {
      --busy_calls_left;
      clock_.t_s += std::min(0.02, timeout_ms / 1000.0);  // the control transfer waits, then times out
      return ReportStatus::kTimeout;
    }
    clock_.t_s += 0.001;
    const ChipSpec& chip = kMk20dx256;
    if (size != chip.header_size + chip.block_size) {
      errors.push_back("report of " + std::to_string(size) + " bytes");
      return ReportStatus::kOk;
    }
    if (booted) errors.push_back("report after the boot report");
    for (size_t i = 3; i < chip.header_size; ++i) {
      if (data[i] != 0) errors.push_back("header byte " + std::to_string(i) + " not zero");
    }
    ++accepted;
    if (data[0] == 0xFF && data[1] == 0xFF && data[2] == 0xFF) {
      for (size_t i = chip.header_size; i < size; ++i) {
        if (data[i] != 0) {
          errors.push_back("boot report with data");
          break;
        }
      }
      booted = true;
      return ReportStatus::kOk;
    }
    const uint32_t address = data[0] | (static_cast<uint32_t>(data[1]) << 8) | (static_cast<uint32_t>(data[2]) << 16);
    if (address % chip.block_size != 0) errors.push_back("unaligned block address " + std::to_string(address));
    if (address + chip.block_size > chip.flash_size) {
      errors.push_back("block beyond flash at " + std::to_string(address));
      return ReportStatus::kOk;
    }
    if (!erased && address != 0) errors.push_back("block written before the erase (block 0 must come first)");
    if (address == 0) {
      if (erased) errors.push_back("block 0 written twice (second erase)");
      if (!erase_started && erase_busy_calls > 0) {
        // Block 0 starts the erase of the whole flash; the transfer is not
        // acknowledged until it is done, so the host resends.
        erase_started = true;
        --accepted;
        busy_calls_left = erase_busy_calls - 1;
        clock_.t_s += std::min(0.02, timeout_ms / 1000.0);
        return ReportStatus::kTimeout;
      }
      erased = true;
      std::fill(flash.begin(), flash.end(), 0xFF);
    } else {
      busy_calls_left = block_busy_calls;
    }
    for (uint32_t i = 0; i < chip.block_size; ++i) flash[address + i] = data[chip.header_size + i];
    written_blocks.push_back(address);
    return ReportStatus::kOk;
  }

  int erase_busy_calls = 20;  // block 0 refused 20 times (0.4 s) while the flash is erased
  int block_busy_calls = 1;
  int vanish_after = -1;  // accepted reports before it disappears; -1 never
  int stall_after = -1;   // accepted reports before every transfer stalls; -1 never
  int accepted = 0;
  int calls = 0;
  int busy_calls_left = 0;
  bool erased = false;
  bool erase_started = false;
  bool booted = false;
  bool vanished = false;
  std::vector<uint32_t> written_blocks;
  std::vector<std::string> errors;

 private:
  FakeClock& clock_;

 public:
  std::vector<uint8_t> flash;
};

}  // namespace boomsense::flasher::testing
