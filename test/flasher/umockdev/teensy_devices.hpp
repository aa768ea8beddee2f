// The two faces a Teensy 3.2 shows on USB, as usbdevfs devices of the test
// bed: Teensyduino's USB serial (16C0:0483; EP0 answers string descriptors,
// the data goes over the CDC ACM tty) and the HalfKay bootloader (16C0:0478),
// which takes the flash image as HID SET_REPORT control transfers.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "usbdevfs_device.hpp"

namespace boomsense::flasher::testbed {

class TeensySerialDevice final : public UsbdevfsDevice {
 public:
  explicit TeensySerialDevice(const std::string& usb_serial) : strings_{"Teensyduino", "USB Serial", usb_serial} {}

 protected:
  ControlReply control(const SetupPacket& setup, uint8_t* data) override;

 private:
  std::vector<std::string> strings_;  // string descriptors 1, 2, 3
};

// A package's MK20DX256 flash as HalfKay left it; one per package, kept
// across its reboots (each enumeration as HalfKay is a new HalfKayDevice).
struct FlashMemory {
  static constexpr uint32_t kSize = 256u * 1024u;
  static constexpr uint32_t kBlock = 1024u;
  std::vector<uint8_t> bytes = std::vector<uint8_t>(kSize, 0x5A);  // the previous program
  std::vector<uint32_t> block_addresses;                           // in the order received
  std::vector<std::string> errors;                                 // what a real HalfKay would refuse
  int erases = 0;
  int boot_reports = 0;
};

struct HalfKayFaults {
  int stall_from_block = -1;  // block report N (0-based) and every later one is stalled
  int hang_from_block = -1;   // block report N and every later one is never answered
  int vanish_at_block = -1;   // unplugged when block report N arrives
};

class HalfKayDevice final : public UsbdevfsDevice {
 public:
  enum class Event { kBooted, kVanished };
  static constexpr double kEraseS = 0.2;    // block 0: the whole flash is erased first
  static constexpr double kBlockS = 0.002;  // programming one 1 KiB block

  HalfKayDevice(FlashMemory& flash, const std::string& usb_serial, HalfKayFaults faults,
                std::function<void(Event)> on_event)
      : flash_(flash), strings_{usb_serial}, faults_(faults), on_event_(std::move(on_event)) {}

 protected:
  ControlReply control(const SetupPacket& setup, uint8_t* data) override;

 private:
  ControlReply report(const uint8_t* data, size_t size);

  FlashMemory& flash_;
  std::vector<std::string> strings_;
  HalfKayFaults faults_;
  std::function<void(Event)> on_event_;
  int block_reports_ = 0;
  bool erased_ = false;
  bool booted_ = false;
};

}  // namespace boomsense::flasher::testbed
