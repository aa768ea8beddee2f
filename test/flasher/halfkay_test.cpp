// The whole HalfKay exchange against a fake device that checks every report.
#include <gtest/gtest.h>

#include "boomsense/flasher/flash_session.hpp"
#include "error_message.hpp"
#include "fake_halfkay.hpp"
#include "hex_writer.hpp"

namespace boomsense::flasher {
namespace {

using testing::FakeClock;
using testing::FakeHalfKay;
using testing::teensy_program;
using testing::to_intel_hex;

FlashImage program_image(size_t size) {
  return make_flash_image(parse_intel_hex(to_intel_hex({{0, teensy_program(size)}}), "fw.hex"), kMk20dx256, "fw.hex");
}

// The one-line error write_image throws, or "no error".
std::string write_error(FakeHalfKay& device, const FlashImage& image, FakeClock& clock) {
  return boomsense::testing::error_message<FlashError>([&] { write_image(device, image, kMk20dx256, clock, nullptr); }, "no error");
}

TEST(HalfKay, GivenImageThenFlashHoldsItExactlyAndDeviceIsBooted) {
  FakeClock clock;
  FakeHalfKay device(clock);
  const FlashImage image = program_image(20'000);
  std::vector<size_t> progress;
  write_image(device, image, kMk20dx256, clock, [&](size_t done, size_t) { progress.push_back(done); });
  EXPECT_TRUE(device.errors.empty()) << device.errors.front();
  EXPECT_TRUE(device.booted);
  EXPECT_EQ(device.written_blocks.size(), 20u);  // ceil(20000 / 1024)
  EXPECT_EQ(progress.size(), 20u);
  EXPECT_TRUE(std::equal(image.bytes.begin(), image.bytes.end(), device.flash.begin()));
}

TEST(HalfKay, GivenErasingForTwoSecondsThenBlockZeroResentWithinItsLongTimeout) {
  FakeClock clock;
  FakeHalfKay device(clock);
  device.erase_busy_calls = 100;  // 100 refused transfers of 20 ms: 2 s < 5 s
  const FlashImage image = program_image(3000);
  write_image(device, image, kMk20dx256, clock, nullptr);
  EXPECT_TRUE(device.errors.empty());
  EXPECT_GT(device.calls, 100);
}

TEST(HalfKay, GivenDeviceNeverReadyThenTimeoutErrorNamesTheBlock) {
  FakeClock clock;
  FakeHalfKay device(clock);
  device.erase_busy_calls = 1'000'000;
  const FlashImage image = program_image(3000);
  const double start_s = clock.now_s();
  EXPECT_EQ(write_error(device, image, clock), "timeout writing block at 0x00000000 (5 s)");
  EXPECT_NEAR(clock.now_s() - start_s, 5.0, 0.1);
}

TEST(HalfKay, GivenDeviceVanishesMidWriteThenErrorNamesTheBlock) {
  FakeClock clock;
  FakeHalfKay device(clock);
  device.vanish_after = 5;  // blocks 0..4 accepted
  EXPECT_EQ(write_error(device, program_image(20'000), clock), "device vanished while writing block at 0x00001400");
  EXPECT_FALSE(device.booted);
}

TEST(HalfKay, GivenDeviceStallsEveryTransferThenErrorSaysStalledAfterTheBlockTimeout) {
  FakeClock clock;
  FakeHalfKay device(clock);
  device.erase_busy_calls = 0;
  device.stall_after = 2;  // blocks 0 and 1 accepted
  const FlashImage image = program_image(20'000);
  const double start_s = clock.now_s();
  EXPECT_EQ(write_error(device, image, clock), "control transfer stalled writing block at 0x00000800 (0.5 s)");
  EXPECT_NEAR(clock.now_s() - start_s, 0.5, 0.1);
  EXPECT_FALSE(device.booted);
}

}  // namespace
}  // namespace boomsense::flasher
