// Server loop on a real pty, driven with a manual clock: forwarding, the
// reopen schedule after an unplug, and the command replies.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "boomsense/protocol/datagram.hpp"
#include "boomsense/replay/pty.hpp"
#include "boomsense/replay/stream.hpp"
#include "boomsense/server/server.hpp"
#include "recording_sink.hpp"

namespace bp = boomsense::protocol;
namespace bs = boomsense::server;

namespace {

// Unit 42's frames first..first+count-1, onto the pty in one write.
void write_frames(boomsense::replay::Pty& pty, size_t first, size_t count) {
  const std::vector<uint8_t> bytes = boomsense::testing::frames_bytes(42, first, count);
  pty.write_all(bytes.data(), bytes.size());
}

struct Rig {
  Rig()
      : link((std::filesystem::temp_directory_path() / ("bs_loop_" + std::to_string(getpid()))).string()),
        pty(link),
        line(link, B115200) {
    EXPECT_EQ(line.open(), "");
    server = std::make_unique<bs::Server>(bs::ServerSettings{}, line, sink, -1, clock);
  }
  void turns(int n) {
    for (int i = 0; i < n; ++i) server->run_once(10);
  }
  std::string link;
  boomsense::replay::Pty pty;
  bs::TermiosSerialLine line;
  boomsense::testing::RecordingSink sink;
  boomsense::daemon::ManualClock clock;
  std::unique_ptr<bs::Server> server;
};

}  // namespace

TEST(ServerLoop, GivenFramesOnThePty_WhenTheLoopRuns_ThenEachIsForwarded) {
  Rig rig;
  write_frames(rig.pty, 0, 50);
  for (int i = 0; i < 100 && rig.sink.frames() < 50; ++i) rig.turns(1);
  EXPECT_EQ(rig.sink.frames(), 50u);
  EXPECT_EQ(rig.server->status().decoder.frames_accepted, 50u);
}

TEST(ServerLoop, GivenAnUnplug_WhenTheDeviceReturns_ThenItIsReopenedOnlyAfterTheRetryIntervalAndForwardingResumes) {
  Rig rig;
  write_frames(rig.pty, 0, 10);
  for (int i = 0; i < 50 && rig.sink.frames() < 10; ++i) rig.turns(1);
  rig.pty.unplug();
  for (int i = 0; i < 50 && rig.server->status().device_open; ++i) rig.turns(1);
  ASSERT_FALSE(rig.server->status().device_open);
  rig.pty.replug();
  // WHEN the clock has not moved, THEN no reopen yet (retry period 0.5 s).
  rig.turns(2);
  EXPECT_FALSE(rig.server->status().device_open);
  rig.clock.advance_us(499'000);
  rig.turns(1);
  EXPECT_FALSE(rig.server->status().device_open);
  rig.clock.advance_us(2'000);
  rig.turns(1);
  ASSERT_TRUE(rig.server->status().device_open);
  EXPECT_EQ(rig.server->status().reconnects, 1u);
  write_frames(rig.pty, 10, 10);
  for (int i = 0; i < 100 && rig.sink.frames() < 20; ++i) rig.turns(1);
  EXPECT_EQ(rig.sink.frames(), 20u);
}

TEST(ServerLoop, GivenCommands_ThenPingStatusAndUnknownGetTheirReplies) {
  Rig rig;
  rig.clock.advance_us(2'500'000);
  EXPECT_EQ(rig.server->handle_command("ping"), "pong");
  EXPECT_EQ(rig.server->handle_command("  ping  "), "pong");
  const std::string status = rig.server->handle_command("status");
  EXPECT_NE(status.find("frames_accepted=0"), std::string::npos);
  EXPECT_NE(status.find("checksum_failures=0"), std::string::npos);
  EXPECT_NE(status.find("bytes_skipped=0"), std::string::npos);
  EXPECT_NE(status.find("reconnects=0"), std::string::npos);
  EXPECT_NE(status.find("uptime_s=2.500"), std::string::npos);
  EXPECT_EQ(rig.server->handle_command("reboot").rfind("error: unknown command 'reboot'", 0), 0u);
  EXPECT_EQ(rig.server->handle_command(""), "");
}
