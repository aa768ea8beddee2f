// SocketCAN: always compiled, exercised on a real CAN_RAW socket only where a
// vcan interface exists or can be created (as root the test creates vcan0
// itself and deletes it afterwards; elsewhere it skips and says why).
#include <gtest/gtest.h>
#include <linux/can.h>
#include <sys/socket.h>
#include <unistd.h>

#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "boomsense/can/filter.hpp"
#include "boomsense/can/j1939.hpp"
#include "boomsense/can/socketcan.hpp"

namespace bc = boomsense::can;

namespace {
// The interface the live test uses: $BOOMSENSE_TEST_VCAN, default vcan0.
std::string vcan_name() {
  const char* env = std::getenv("BOOMSENSE_TEST_VCAN");
  return env != nullptr && *env != '\0' ? env : "vcan0";
}

// Runs a shell command, returns its exit status and its output (one line).
int run(const std::string& command, std::string& output) {
  output.clear();
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return -1;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p) != nullptr) output += buf;
  while (!output.empty() && (output.back() == '\n' || output.back() == '\r')) output.pop_back();
  for (char& c : output)
    if (c == '\n') c = ' ';
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Creates the vcan interface when missing and allowed (root, `ip` present);
// removes it again at the end of the test program if it created it.
struct VcanFixture {
  bool created = false;
  std::string name = vcan_name();
  ~VcanFixture() {
    std::string out;
    if (created) run("ip link delete dev " + name, out);
  }
};
VcanFixture& vcan() {
  static VcanFixture f;
  return f;
}

// Why the vcan interface cannot be used here, or empty if it can.
std::string vcan_unavailable_reason() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0)
    return std::string("this kernel has no CAN sockets (socket(PF_CAN, CAN_RAW): ") + std::strerror(errno) + ")";
  ::close(fd);
  VcanFixture& f = vcan();
  std::string why;
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      bc::SocketCanSource probe(f.name, {});
      return {};
    } catch (const std::exception& e) {
      why = e.what();
    }
    if (attempt == 1 || ::geteuid() != 0) break;
    std::string out;
    if (run("ip link add dev " + f.name + " type vcan && ip link set up " + f.name, out) != 0)
      return "no usable " + f.name + " (" + why + ") and creating it failed: " + out;
    f.created = true;
  }
  return "no usable " + f.name + " (" + why + "); create it with `ip link add dev " + f.name +
         " type vcan && ip link set up " + f.name + "` or set BOOMSENSE_TEST_VCAN";
}

bc::CanFrame frame(uint32_t id, bool extended, uint8_t first_byte) {
  bc::CanFrame f;
  f.id = id;
  f.extended = extended;
  f.len = 8;
  f.data[0] = first_byte;
  return f;
}
}  // namespace

TEST(SocketCan, OpeningAMissingInterfaceIsAOneLineErrorNamingIt) {
  try {
    bc::SocketCanSource source("nosuchcan9", {});
    FAIL() << "opened a nonexistent interface";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("socketcan nosuchcan9: ", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
  EXPECT_THROW(bc::SocketCanSource("an-interface-name-too-long", {}), std::runtime_error);
}

TEST(SocketCan, ReferenceFiltersPassTheReferenceAndItsTransportOnly) {
  bc::ReferenceLayout layout;
  auto filters = bc::reference_filters(layout);
  EXPECT_TRUE(bc::passes(filters, frame(0x0CFF1080, true, 0)));
  EXPECT_FALSE(bc::passes(filters, frame(0x0CFF1081, true, 0)));
  EXPECT_FALSE(bc::passes(filters, frame(0x080, false, 0)));
  EXPECT_FALSE(
      bc::passes(filters, frame(bc::encode_j1939_id({7, 0xEC00, 0x80, 0xFF}), true, 0)));  // 8-byte layout: no TP
  layout.length_bytes = 16;
  filters = bc::reference_filters(layout);
  EXPECT_TRUE(bc::passes(filters, frame(bc::encode_j1939_id({7, 0xEC00, 0x80, 0xFF}), true, 0)));
  EXPECT_TRUE(bc::passes(filters, frame(bc::encode_j1939_id({5, 0xEB00, 0x80, 0x25}), true, 0)));
  EXPECT_FALSE(bc::passes(filters, frame(bc::encode_j1939_id({7, 0xEB00, 0x81, 0xFF}), true, 0)));
  EXPECT_FALSE(bc::passes(filters, frame(bc::encode_j1939_id({7, 0xEA00, 0x80, 0xFF}), true, 0)));
}

TEST(SocketCan, GivenVcanWhenFramesAreSentThenOnlyFilteredOnesArriveWithKernelTimestamps) {
  const std::string reason = vcan_unavailable_reason();
  if (!reason.empty()) GTEST_SKIP() << "SocketCAN not testable here: " << reason;
  bc::SocketCanSource rx(vcan().name, bc::reference_filters(bc::ReferenceLayout{}));
  bc::SocketCanSource tx(vcan().name, {});
  ASSERT_TRUE(tx.write(frame(0x0CFF1081, true, 1)));  // other source: filtered
  ASSERT_TRUE(tx.write(frame(0x123, false, 2)));      // standard id: filtered
  ASSERT_TRUE(tx.write(frame(0x0CFF1080, true, 3)));  // the reference
  bc::CanFrame got;
  ASSERT_EQ(rx.read(got, 1000), bc::CanReadStatus::kFrame);
  EXPECT_TRUE(got.extended);
  EXPECT_EQ(got.id, 0x0CFF1080u);
  EXPECT_EQ(got.data[0], 3);
  EXPECT_GT(got.t_us, 1000000000LL * 1000000LL);
  EXPECT_EQ(rx.read(got, 50), bc::CanReadStatus::kTimeout);
}
