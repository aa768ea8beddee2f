// Host pieces of the virtual package: serial via equation 1, fault schedule
// parsing, the pty line and the crane-simulator adapter.
#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "boomsense/firmware/mpu6050.hpp"
#include "boomsense/virtual_imu/virtual_package.hpp"

namespace boomsense::firmware {
namespace {

using namespace boomsense::virtual_imu;

TEST(VirtualPackage, GivenSerialThenFactoryOffsetsReproduceItThroughEquation1) {
  for (uint32_t serial : {0u, 1u, 4660u, 1193046u, 0xFFFFFFu}) {
    const FactoryOffsets o = offsets_for_serial(serial);
    EXPECT_EQ(serial_from_offsets(o.x, o.y, o.z), serial);
  }
  EXPECT_THROW(offsets_for_serial(0x1000000u), std::invalid_argument);
}

TEST(VirtualPackage, GivenFaultSpecThenParsesKindStartAndDuration) {
  const FaultEvent e = parse_fault("short@2.5+1");
  EXPECT_EQ(e.kind, FaultEvent::Kind::kShort);
  EXPECT_DOUBLE_EQ(e.start_s, 2.5);
  EXPECT_DOUBLE_EQ(e.duration_s, 1.0);
  EXPECT_EQ(parse_fault("reset@3").duration_s, 0.0);
  EXPECT_THROW(parse_fault("melt@1"), std::invalid_argument);
  EXPECT_THROW(parse_fault("missing"), std::invalid_argument);
  EXPECT_THROW(parse_fault("missing@1x"), std::invalid_argument);
  EXPECT_THROW(parse_fault("missing@-1"), std::invalid_argument);
}

TEST(PtySerial, WhenFramesWrittenThenReaderOfTheLinkReceivesThemUnchanged) {
  const auto link = std::filesystem::temp_directory_path() / ("fw_pty_test_" + std::to_string(::getpid()));
  {
    PtySerial pty(link.string());
    ASSERT_TRUE(std::filesystem::is_symlink(link));
    const int fd = ::open(link.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK);
    ASSERT_GE(fd, 0);
    // 0x0D and 0x0A must pass unchanged (raw mode: no CR/LF translation).
    const uint8_t bytes[] = {0x0D, 0x0A, 0x00, 0xFF, 0x0D};
    ASSERT_TRUE(pty.can_write(sizeof(bytes)));
    pty.write(bytes, sizeof(bytes));
    pollfd p{fd, POLLIN, 0};
    ASSERT_EQ(::poll(&p, 1, 1000), 1);
    uint8_t got[16] = {};
    ASSERT_EQ(::read(fd, got, sizeof(got)), static_cast<ssize_t>(sizeof(bytes)));
    for (size_t i = 0; i < sizeof(bytes); ++i) EXPECT_EQ(got[i], bytes[i]);
    ::close(fd);
  }
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link)));  // removed on exit
}

TEST(PtySerial, GivenNobodyReadingThenDropsWholeFramesInsteadOfBlocking) {
  PtySerial pty("");
  const uint8_t frame[24] = {0x0D};
  int written = 0;
  // The pty moves bytes into the slave's queue asynchronously, so give it
  // time now and then, as the 1 kHz loop does.
  for (int i = 0; i < 2000; ++i) {
    if (pty.can_write(sizeof(frame))) {
      pty.write(frame, sizeof(frame));
      ++written;
    }
    if (i % 50 == 0) ::usleep(2000);
  }
  EXPECT_LT(written, 2000);
  EXPECT_GT(pty.bytes_dropped(), 0u);
}

TEST(PtySerial, GivenLinkPathIsARegularFileThenRefusesToReplaceIt) {
  const auto path = std::filesystem::temp_directory_path() / ("fw_pty_file_" + std::to_string(::getpid()));
  std::ofstream(path) << "keep me";
  EXPECT_THROW(PtySerial pty(path.string()), std::runtime_error);
  std::ifstream in(path);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "keep me");
  std::filesystem::remove(path);
}

class RampSource final : public sim::UnitMotionSource {
 public:
  sim::SensorTruth sample(int unit, double t_s) override {
    if (unit < 1 || unit > 6) throw std::out_of_range("unit");
    sim::SensorTruth truth;
    truth.specific_force_mps2 = {t_s, 0.0, 9.81};
    truth.angular_rate_radps = {0.0, static_cast<double>(unit), 0.0};
    truth.die_temp_degC = 30.0;
    return truth;
  }
};

TEST(SimUnitMotion, GivenSimulatorTruthThenConvertsMicrosecondsToSecondsPerUnit) {
  RampSource source;
  SimUnitMotion motion(source, 4);
  const MotionSample s = motion.sample(2'500'000);
  EXPECT_FLOAT_EQ(s.specific_force_mps2[0], 2.5f);
  EXPECT_FLOAT_EQ(s.angular_rate_radps[1], 4.0f);
  EXPECT_FLOAT_EQ(s.temperature_degC, 30.0f);
}

}  // namespace
}  // namespace boomsense::firmware
