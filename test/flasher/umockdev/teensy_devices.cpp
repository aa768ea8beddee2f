#include "teensy_devices.hpp"

#include <algorithm>
#include <cstdio>

namespace boomsense::flasher::testbed {
namespace {

// GET_DESCRIPTOR (USB 2.0 section 9.4.3) of a string: IN, standard, device.
bool is_get_string(const SetupPacket& s) { return s.request_type == 0x80 && s.request == 6 && (s.value >> 8) == 3; }

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%08X", v);
  return buf;
}

}  // namespace

ControlReply TeensySerialDevice::control(const SetupPacket& setup, uint8_t* data) {
  ControlReply reply;
  if (!is_get_string(setup)) {
    reply.kind = ControlReply::Kind::kStall;
    return reply;
  }
  reply.in_length = string_descriptor(strings_, static_cast<uint8_t>(setup.value & 0xFFu), data, setup.length);
  if (reply.in_length == 0) reply.kind = ControlReply::Kind::kStall;
  return reply;
}

ControlReply HalfKayDevice::control(const SetupPacket& setup, uint8_t* data) {
  ControlReply reply;
  if (is_get_string(setup)) {
    reply.in_length = string_descriptor(strings_, static_cast<uint8_t>(setup.value & 0xFFu), data, setup.length);
    if (reply.in_length == 0) reply.kind = ControlReply::Kind::kStall;
    return reply;
  }
  // HID 1.11 section 7.2.2 SET_REPORT: class request to the interface,
  // wValue = report type (2, output) << 8 | report ID (0).
  if (setup.request_type != 0x21 || setup.request != 0x09 || setup.value != 0x0200 || setup.index != 0) {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "unexpected control request %02X %02X %04X %04X", setup.request_type, setup.request,
                  setup.value, setup.index);
    flash_.errors.emplace_back(buf);
    reply.kind = ControlReply::Kind::kStall;
    return reply;
  }
  return report(data, setup.length);
}

ControlReply HalfKayDevice::report(const uint8_t* data, size_t size) {
  ControlReply reply;
  constexpr size_t kHeader = 64;
  if (size != kHeader + FlashMemory::kBlock) {
    flash_.errors.push_back("report of " + std::to_string(size) + " bytes");
    reply.kind = ControlReply::Kind::kStall;
    return reply;
  }
  if (booted_) flash_.errors.emplace_back("report after the boot report");
  for (size_t i = 3; i < kHeader; ++i) {
    if (data[i] != 0) {
      flash_.errors.push_back("header byte " + std::to_string(i) + " not zero");
      break;
    }
  }
  const uint32_t address = data[0] | (static_cast<uint32_t>(data[1]) << 8) | (static_cast<uint32_t>(data[2]) << 16);
  if (address == 0xFFFFFFu) {
    if (std::any_of(data + kHeader, data + size, [](uint8_t b) { return b != 0; }))
      flash_.errors.emplace_back("boot report with data");
    booted_ = true;
    ++flash_.boot_reports;
    on_event_(Event::kBooted);
    return reply;
  }
  const int n = block_reports_++;
  if (faults_.vanish_at_block >= 0 && n >= faults_.vanish_at_block) {
    reply.kind = ControlReply::Kind::kGone;
    on_event_(Event::kVanished);
    return reply;
  }
  if (faults_.stall_from_block >= 0 && n >= faults_.stall_from_block) {
    reply.kind = ControlReply::Kind::kStall;
    return reply;
  }
  if (faults_.hang_from_block >= 0 && n >= faults_.hang_from_block) {
    reply.kind = ControlReply::Kind::kNeverAnswer;
    return reply;
  }
  if (address % FlashMemory::kBlock != 0) flash_.errors.push_back("unaligned block address " + hex32(address));
  if (address + FlashMemory::kBlock > FlashMemory::kSize) {
    flash_.errors.push_back("block beyond the flash at " + hex32(address));
    reply.kind = ControlReply::Kind::kStall;
    return reply;
  }
  if (address == 0) {
    if (erased_) flash_.errors.emplace_back("block 0 written twice (a second erase)");
    erased_ = true;
    ++flash_.erases;
    std::fill(flash_.bytes.begin(), flash_.bytes.end(), 0xFF);
    reply.delay_s = kEraseS;
  } else {
    if (!erased_) flash_.errors.push_back("block " + hex32(address) + " before block 0 (no erase)");
    reply.delay_s = kBlockS;
  }
  std::copy(data + kHeader, data + size, flash_.bytes.begin() + address);
  flash_.block_addresses.push_back(address);
  return reply;
}

}  // namespace boomsense::flasher::testbed
