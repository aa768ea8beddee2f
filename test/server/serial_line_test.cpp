// TermiosSerialLine on a real pseudo-terminal.
#include <gtest/gtest.h>

#include <poll.h>
#include <unistd.h>

#include <filesystem>

#include "boomsense/replay/pty.hpp"
#include "boomsense/server/serial_line.hpp"

namespace bs = boomsense::server;

namespace {
std::string temp_link(const char* tag) {
  return (std::filesystem::temp_directory_path() / (std::string("bs_serial_") + tag + std::to_string(getpid())))
      .string();
}

bs::ReadResult read_with_wait(bs::SerialLine& line, uint8_t* buf, size_t cap) {
  for (int i = 0; i < 100; ++i) {
    pollfd p{line.fd(), POLLIN, 0};
    ::poll(&p, 1, 20);
    const auto r = line.read(buf, cap);
    if (r.status != bs::ReadResult::Status::kWouldBlock) return r;
  }
  return {};
}
}  // namespace

TEST(BaudToSpeed, GivenStandardAndOddRates_ThenOnlyStandardOnesMap) {
  EXPECT_EQ(bs::baud_to_speed(115200), B115200);
  EXPECT_EQ(bs::baud_to_speed(460800), B460800);
  EXPECT_FALSE(bs::baud_to_speed(12345).has_value());
  EXPECT_FALSE(bs::baud_to_speed(0).has_value());
}

TEST(TermiosSerialLine, GivenAMissingDevice_WhenOpened_ThenTheReasonIsReturned) {
  bs::TermiosSerialLine line("/nonexistent/ttyACM9", B115200);
  EXPECT_EQ(line.open(), "No such file or directory");
  EXPECT_FALSE(line.is_open());
}

TEST(TermiosSerialLine, GivenAPty_WhenCrAndLfBytesAreWritten_ThenTheyArriveUntranslated) {
  boomsense::replay::Pty pty(temp_link("raw"));
  bs::TermiosSerialLine line(pty.link(), B115200);
  ASSERT_EQ(line.open(), "");
  const uint8_t bytes[] = {0x0D, 0x0A, 0x0D, 0x00, 0xFF, 0x03, 0x11, 0x13};  // CR, LF, ^C, XON/XOFF
  pty.write_all(bytes, sizeof bytes);
  uint8_t got[64];
  size_t n = 0;
  while (n < sizeof bytes) {
    const auto r = read_with_wait(line, got + n, sizeof got - n);
    ASSERT_EQ(r.status, bs::ReadResult::Status::kData);
    n += r.size;
  }
  ASSERT_EQ(n, sizeof bytes);
  EXPECT_TRUE(std::equal(bytes, bytes + sizeof bytes, got));
}

TEST(TermiosSerialLine, GivenAnOpenPty_WhenTheMasterCloses_ThenReadReportsLost) {
  boomsense::replay::Pty pty(temp_link("hup"));
  bs::TermiosSerialLine line(pty.link(), B115200);
  ASSERT_EQ(line.open(), "");
  pty.unplug();
  uint8_t buf[16];
  const auto r = read_with_wait(line, buf, sizeof buf);
  EXPECT_EQ(r.status, bs::ReadResult::Status::kLost);
}
