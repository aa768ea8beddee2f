// The termios half of the real transport, on a real pty (no USB needed): the
// 134-baud reboot request and counting frames read back.
#include <termios.h>

#include <gtest/gtest.h>

#include <thread>

#include "boomsense/virtual_imu/virtual_package.hpp"
#include "boomsense/flasher/libusb_transport.hpp"
#include "boomsense/protocol/frame.hpp"

namespace boomsense::flasher {
namespace {

// Writes all of it once the pty has room: the unit side of these tests
// never drops bytes.
void write_when_room(virtual_imu::PtySerial& pty, const uint8_t* data, size_t size) {
  while (!pty.can_write(size)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  pty.write(data, size);
}

TEST(PosixUnitSerialLine, WhenBootloaderRequestedThenPortIsSetTo134Baud) {
  virtual_imu::PtySerial pty("");
  PosixUnitSerialLine line;
  line.request_bootloader(pty.slave_path());
  // Teensyduino reboots into HalfKay when the host sets 134 baud; the pty
  // keeps the setting, so read it back.
  FILE* f = std::fopen(pty.slave_path().c_str(), "r");
  ASSERT_NE(f, nullptr);
  termios tio{};
  ASSERT_EQ(tcgetattr(fileno(f), &tio), 0);
  EXPECT_EQ(cfgetospeed(&tio), static_cast<speed_t>(B134));
  std::fclose(f);
}

TEST(PosixUnitSerialLine, GivenMissingPortThenErrorNamesIt) {
  PosixUnitSerialLine line;
  try {
    line.request_bootloader("/dev/nonexistent-tty");
    FAIL();
  } catch (const FlashError& e) {
    EXPECT_EQ(std::string(e.what()), "/dev/nonexistent-tty: No such file or directory");
  }
}

TEST(PosixUnitSerialLine, GivenUnitStreamingThenCountsValidFramesOnly) {
  virtual_imu::PtySerial pty("");
  std::thread writer([&pty] {
    uint8_t bytes[protocol::kFrameSize];
    for (int i = 0; i < 300; ++i) {
      protocol::ImuFrame frame;
      frame.serial = 42;
      frame.device_us = static_cast<uint32_t>(i) * 1000u;
      protocol::encode_frame(frame, bytes);
      if (i % 10 == 0) bytes[5] ^= 0xFF;  // corrupted: checksum fails
      write_when_room(pty, bytes, sizeof(bytes));
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  PosixUnitSerialLine line;
  const ReadBack read = line.read_back(pty.slave_path(), 1.0);
  writer.join();
  EXPECT_GE(read.valid_frames, 200u);
  EXPECT_LE(read.valid_frames, 270u);  // 30 of 300 corrupted
  EXPECT_EQ(read.version, "");
}

TEST(PosixUnitSerialLine, GivenOkLineAmongTheFramesThenReadBackHasItsVersion) {
  virtual_imu::PtySerial pty("");
  std::thread writer([&pty] {
    uint8_t bytes[protocol::kFrameSize];
    for (int i = 0; i < 200; ++i) {
      if (i == 50) {
        const std::string ok = "boomsense-imu: ok serial 42 version 0.1.0+g0123456789\n";
        write_when_room(pty, reinterpret_cast<const uint8_t*>(ok.data()), ok.size());
      }
      protocol::ImuFrame frame;
      frame.serial = 42;
      protocol::encode_frame(frame, bytes);
      write_when_room(pty, bytes, sizeof(bytes));
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  PosixUnitSerialLine line;
  const ReadBack read = line.read_back(pty.slave_path(), 0.8);
  writer.join();
  EXPECT_EQ(read.version, "0.1.0+g0123456789");
  EXPECT_GE(read.valid_frames, 150u);
}

}  // namespace
}  // namespace boomsense::flasher
