// The client's channels beyond the cabin, below the process level: the CAN
// pose output's schedule and rules, the MQTT payloads, broker URLs, and a
// publisher without a broker. (egress_test.py runs them against mosquitto.)
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <utility>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "boomsense/can/j1939.hpp"
#include "boomsense/can/pose_output.hpp"
#include "boomsense/live/mqtt_publisher.hpp"
#include "boomsense/live/pose_can_output.hpp"
#include "boomsense/live/telemetry.hpp"
#include "recording_can_sink.hpp"

namespace bl = boomsense::live;
namespace bc = boomsense::can;

namespace {

using boomsense::testing::RecordingCanSink;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

bl::PoseEstimate estimate_at(double t_s) {
  bl::PoseEstimate v;
  v.valid = true;
  v.t_s = t_s;
  v.q.q1_rad = 10 * kDeg;
  v.q.q2_rad = 20 * kDeg;
  v.q.q3_rad = -30 * kDeg;
  v.q.q4_m = 4.5;
  return v;
}

constexpr int64_t kT0_us = 1'700'000'000'000'000;

}  // namespace

TEST(PoseCanOutput, GivenTicksEveryMillisecondThenClaimFirstThenPoseAtTheRateWithTheEstimate) {
  std::vector<bc::CanFrame> sent;
  const bc::PoseOutputConfig cfg = bc::default_pose_output();
  bl::PoseCanOutput out(cfg, 100.0, std::make_unique<RecordingCanSink>(&sent));
  for (int64_t ms = 0; ms < 1000; ++ms) {
    const int64_t now = kT0_us + ms * 1000;
    out.tick(now, estimate_at(static_cast<double>(now) * 1e-6 - 0.002));
  }
  ASSERT_GE(sent.size(), 2u);
  EXPECT_EQ(bc::decode_j1939_id(sent[0].id).pgn, bc::kPgnAddressClaimed);
  const size_t poses = sent.size() - 1;
  EXPECT_EQ(poses, 100u);
  EXPECT_EQ(out.stats().sent, 100u);
  EXPECT_EQ(sent[2].t_us - sent[1].t_us, 10'000);
  const auto q = bc::decode_reference_payload(cfg.layout, sent[5].data.data(), sent[5].len, sent[5].t_us);
  ASSERT_TRUE(q);
  EXPECT_NEAR(q->q.q2_rad * 180 / 3.141592653589793, 20.0, 0.01);
  EXPECT_NEAR(q->q.q3_rad * 180 / 3.141592653589793, -30.0, 0.01);
  EXPECT_NEAR(q->q.q4_m, 4.5, 0.001);
}

TEST(PoseCanOutput, GivenAnOldOrMissingEstimateThenNothingIsSentAndItIsCounted) {
  std::vector<bc::CanFrame> sent;
  bl::PoseCanOutput out(bc::default_pose_output(), 100.0, std::make_unique<RecordingCanSink>(&sent));
  out.tick(kT0_us, bl::PoseEstimate{});                        // no estimate yet
  out.tick(kT0_us + 10'000, estimate_at(1'699'999'999.0));  // 1 s old: the units fell silent
  EXPECT_EQ(sent.size(), 1u);                               // the claim only
  EXPECT_EQ(out.stats().skipped_no_estimate, 2u);
}

TEST(PoseCanOutput, GivenAStallThenTheScheduleRestartsInsteadOfSendingABurst) {
  std::vector<bc::CanFrame> sent;
  bl::PoseCanOutput out(bc::default_pose_output(), 100.0, std::make_unique<RecordingCanSink>(&sent));
  out.tick(kT0_us, estimate_at(1'700'000'000.0));
  out.tick(kT0_us + 500'000, estimate_at(1'700'000'000.5));  // half a second without a turn
  out.tick(kT0_us + 501'000, estimate_at(1'700'000'000.5));
  out.tick(kT0_us + 510'000, estimate_at(1'700'000'000.51));
  EXPECT_EQ(out.stats().sent, 3u);
}

TEST(PoseCanOutput, GivenAHigherPriorityClaimOfOurAddressThenSilentAndADefendedClaimIsResent) {
  std::vector<bc::CanFrame> sent, bus;
  const bc::PoseOutputConfig cfg = bc::default_pose_output();
  bl::PoseCanOutput out(cfg, 100.0, std::make_unique<RecordingCanSink>(&sent, &bus));
  out.tick(kT0_us, estimate_at(1'700'000'000.0));
  bus.push_back(bc::address_claim_frame(cfg.layout.source, cfg.name + 1, kT0_us));  // we win: claim again
  out.tick(kT0_us + 10'000, estimate_at(1'700'000'000.01));
  size_t claims = 0;
  for (const auto& f : sent) claims += bc::decode_j1939_id(f.id).pgn == bc::kPgnAddressClaimed;
  EXPECT_EQ(claims, 2u);
  bus.push_back(bc::address_claim_frame(cfg.layout.source, cfg.name - 1, kT0_us));  // we lose
  const size_t before = sent.size();
  for (int i = 2; i < 50; ++i) out.tick(kT0_us + i * 10'000, estimate_at(1'700'000'000.0 + i * 0.01));
  EXPECT_TRUE(out.stats().silenced);
  EXPECT_EQ(sent.size(), before);
}

TEST(Telemetry, GivenASnapshotThenPoseCarriesJointsToolAndQualityAndStaleUnitsShow) {
  bl::Snapshot s;
  s.now_s = 100.0;
  s.estimate = estimate_at(99.99);
  s.estimate.tool_m = {5.0, -1.0, 2.5};
  for (int u = 1; u <= 6; ++u) {
    bl::UnitStatus v;
    v.unit = u;
    v.stale = false;
    v.rate_hz = 1000;
    s.units.push_back(v);
  }
  auto j = nlohmann::json::parse(bl::pose_payload(s));
  EXPECT_NEAR(j["q2_deg"].get<double>(), 20.0, 1e-12);
  EXPECT_NEAR(j["q1_deg"].get<double>(), 10.0, 1e-12);
  EXPECT_EQ(j["tool_m"], nlohmann::json({5.0, -1.0, 2.5}));
  EXPECT_EQ(j["quality"]["q2"], "ok");
  EXPECT_EQ(j["quality"]["q3"], "ok");
  EXPECT_EQ(j["quality"]["q1"], "relative");
  EXPECT_EQ(j["quality"]["q4"], "assumed");  // no ECU reference
  // The estimate's own quality is what the payload says (LiveEstimator::estimate_at judges it).
  s.estimate.quality.q3 = bl::JointQuality::kStale;
  s.estimate.quality.q2 = bl::JointQuality::kExtrapolated;
  s.estimate.quality.q4 = bl::JointQuality::kReference;
  s.units[2].stale = true;
  j = nlohmann::json::parse(bl::pose_payload(s));
  EXPECT_EQ(j["quality"]["q2"], "extrapolated");
  EXPECT_EQ(j["quality"]["q3"], "stale");
  EXPECT_EQ(j["quality"]["q4"], "reference");
  s.estimate.valid = false;
  EXPECT_TRUE(bl::pose_payload(s).empty());
  const auto u = nlohmann::json::parse(bl::units_payload(s));
  EXPECT_EQ(u["units"].size(), 6u);
  EXPECT_EQ(u["units"][2]["stale"], true);
  EXPECT_EQ(u["units"][2]["path_delay_ms"], 0.0);  // the page's unit fields, the same function
}

TEST(Telemetry, GivenAnImpactRecordThenEveryFieldIsInThePayload) {
  bl::ImpactEstimate r;
  r.id = 7;
  r.t_s = 12.5;
  r.span = 3;
  r.position = 0.25;
  r.at_m = {1, 2, 3};
  r.magnitude_mps2 = 40;
  r.primary_unit = 3;
  r.units_detected = 5;
  r.fit_cost = 0.8;
  const auto j = nlohmann::json::parse(bl::impact_payload(r));
  EXPECT_EQ(j["id"], 7);
  EXPECT_EQ(j["span"], 3);
  EXPECT_EQ(j["at_m"], nlohmann::json({1.0, 2.0, 3.0}));
  EXPECT_EQ(j["units_detected"], 5);
}

TEST(MqttUrl, GivenUrlsThenHostPortAndTlsOrTheReason) {
  std::string why;
  auto e = bl::parse_mqtt_url("mqtt://broker.local", &why);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->host, "broker.local");
  EXPECT_EQ(e->port, 1883);
  EXPECT_FALSE(e->tls);
  e = bl::parse_mqtt_url("mqtts://10.0.0.5:9883/", &why);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->port, 9883);
  EXPECT_TRUE(e->tls);
  e = bl::parse_mqtt_url("mqtts://[::1]", &why);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->host, "::1");
  EXPECT_EQ(e->port, 8883);
  e = bl::parse_mqtt_url("mqtt://[fe80::1:2]:1884", &why);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->host, "fe80::1:2");
  EXPECT_EQ(e->port, 1884);
  for (const char* bad : {"tcp://h:1", "mqtt://", "mqtt://h:0", "mqtt://h:70000", "mqtt://h:x", "mqtt://u@h",
                          "mqtt://h/topic", "mqtt://h:", "mqtt://:1883", "mqtt://[]:1", "mqtt://[h]", "mqtt://[::1"}) {
    why.clear();
    EXPECT_FALSE(bl::parse_mqtt_url(bad, &why)) << bad;
    EXPECT_FALSE(why.empty()) << bad;
  }
  // Issue 24: an IPv6 address without brackets was host ':' port 1; a blank
  // or a control byte in the host was taken as part of the name.
  EXPECT_FALSE(bl::parse_mqtt_url("mqtt://::1", &why));
  EXPECT_NE(why.find("IPv6 address goes in brackets"), std::string::npos) << why;
  EXPECT_FALSE(bl::parse_mqtt_url("mqtt:// h", &why));
  EXPECT_EQ(why, "has ' ' in its host name (letters, digits, '-', '.' and '_' only)");
  EXPECT_FALSE(bl::parse_mqtt_url("mqtt://h\x01", &why));
  EXPECT_NE(why.find("byte 0x01"), std::string::npos) << why;
}

namespace {

// A sink that cannot take frames (a stalled reader), then can.
class StalledSink final : public bl::CanFrameSink {
 public:
  bl::SendResult next = bl::SendResult::kDropped;
  bool reader = false;
  std::vector<bc::CanFrame> sent;
  bl::SendResult send(const bc::CanFrame& f) override {
    if (next == bl::SendResult::kSent) sent.push_back(f);
    return next;
  }
  bool take_new_reader() override { return std::exchange(reader, false); }
  std::string describe() const override { return "stalled sink"; }
  std::string problem() const override { return "the reader is not reading"; }
};

}  // namespace

TEST(PoseCanOutput, GivenASinkThatCannotTakeFramesThenEachPeriodIsCountedDroppedAndANewReaderGetsTheClaimFirst) {
  auto owned = std::make_unique<StalledSink>();
  StalledSink* sink = owned.get();
  bl::PoseCanOutput out(bc::default_pose_output(), 100.0, std::move(owned));
  // GIVEN a sink that drops everything for 1 s (100 periods)
  for (int64_t ms = 0; ms < 1000; ++ms)
    out.tick(kT0_us + ms * 1000, estimate_at(1'700'000'000.0 + static_cast<double>(ms) * 1e-3));
  // THEN each period is one message dropped (the claim, tried again), none sent
  EXPECT_EQ(out.stats().dropped, 100u);
  EXPECT_EQ(out.stats().sent, 0u);
  EXPECT_EQ(out.stats().send_errors, 0u);
  // WHEN it takes frames again: the claim first, then the pose
  sink->next = bl::SendResult::kSent;
  out.tick(kT0_us + 1'000'000, estimate_at(1'700'000'001.0));
  ASSERT_EQ(sink->sent.size(), 2u);
  EXPECT_EQ(bc::decode_j1939_id(sink->sent[0].id).pgn, bc::kPgnAddressClaimed);
  // and a new reader of the stream gets the claim again before its first pose
  sink->reader = true;
  out.tick(kT0_us + 1'010'000, estimate_at(1'700'000'001.01));
  ASSERT_EQ(sink->sent.size(), 4u);
  EXPECT_EQ(bc::decode_j1939_id(sink->sent[2].id).pgn, bc::kPgnAddressClaimed);
  EXPECT_EQ(out.stats().sent, 2u);
  // A write error is counted apart.
  sink->next = bl::SendResult::kFailed;
  out.tick(kT0_us + 1'020'000, estimate_at(1'700'000'001.02));
  EXPECT_EQ(out.stats().send_errors, 1u);
}

TEST(CandumpStreamSink, GivenAFifoWithoutReaderThenStalledThenClosedThenEveryFrameIsDecidedAtOnce) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("bs_fifo_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto fifo = dir / "pose.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // GIVEN no reader: the sink opens without waiting and drops
  bl::CandumpStreamSink sink(fifo, "can0");
  bc::CanFrame f = bc::address_claim_frame(0xB0, 1, kT0_us);
  EXPECT_EQ(sink.send(f), bl::SendResult::kDropped);
  EXPECT_EQ(sink.problem(), "no reader on the FIFO");
  // WHEN a reader opens it: the next try (0.2 s later) reaches it
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  f.t_us = kT0_us + 100'000;
  EXPECT_EQ(sink.send(f), bl::SendResult::kDropped) << "tried again too soon";
  f.t_us = kT0_us + 250'000;
  EXPECT_EQ(sink.send(f), bl::SendResult::kSent);
  EXPECT_TRUE(sink.take_new_reader());
  EXPECT_FALSE(sink.take_new_reader());
  // WHEN the reader stops reading: the pipe fills, then frames are dropped, never waited for
  size_t sent = 0;
  bl::SendResult r = bl::SendResult::kSent;
  for (int i = 0; i < 100'000 && r == bl::SendResult::kSent; ++i) {
    r = sink.send(f);
    sent += r == bl::SendResult::kSent ? 1 : 0;
  }
  EXPECT_EQ(r, bl::SendResult::kDropped);
  EXPECT_EQ(sink.problem(), "the FIFO is full: its reader is not reading");
  EXPECT_GT(sent, 100u);
  // THEN what it holds are whole lines
  std::string got(1 << 20, '\0');
  const ssize_t n = ::read(reader, got.data(), got.size());
  ASSERT_GT(n, 0);
  got.resize(static_cast<size_t>(n));
  EXPECT_EQ(got.back(), '\n');
  // WHEN the reader closes it: dropped (EPIPE, no SIGPIPE death), reopened for the next reader
  ::close(reader);
  std::signal(SIGPIPE, SIG_IGN);
  f.t_us = kT0_us + 1'000'000;
  EXPECT_EQ(sink.send(f), bl::SendResult::kDropped);
  EXPECT_EQ(sink.problem(), "its reader closed the FIFO");
  std::filesystem::remove_all(dir);
}

TEST(CandumpStreamSink, GivenAnExistingFileThenTheNextNameIsWrittenAndAnAbandonedEmptyOneIsRemoved) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("bs_cansink_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "pose.log") << "kept\n"; }
  {
    bl::CandumpStreamSink a(dir / "pose.log", "can0");
    EXPECT_EQ(a.path(), dir / "pose-1.log");
    EXPECT_EQ(a.send(bc::address_claim_frame(0xB0, 1, kT0_us)), bl::SendResult::kSent);
    a.abandon();  // it holds a frame: kept
  }
  {
    bl::CandumpStreamSink b(dir / "pose.log", "can0");
    EXPECT_EQ(b.path(), dir / "pose-2.log");
    b.abandon();  // nothing written: removed
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "pose-1.log"));
  EXPECT_FALSE(std::filesystem::exists(dir / "pose-2.log"));
  std::ifstream in(dir / "pose.log");
  std::string kept;
  std::getline(in, kept);
  EXPECT_EQ(kept, "kept");
  std::filesystem::remove_all(dir);
}

TEST(MqttPublisher, GivenNoBrokerThenPosesAreDroppedImpactsKeptBoundedAndTheStopIsQuick) {
  bl::MqttSettings s;
  s.endpoint.host = "127.0.0.1";
  s.endpoint.port = 1;  // nothing listens on port 1 here
  s.crane_id = "unit-test";
  s.impact_capacity = 3;
  const auto start = std::chrono::steady_clock::now();
  {
    bl::MqttPublisher p(s);
    EXPECT_EQ(p.topic("pose"), "boomsense/unit-test/pose");
    for (int i = 0; i < 5; ++i) p.publish_impact("{\"id\":" + std::to_string(i) + "}");
    for (int i = 0; i < 10; ++i) p.publish_pose("{}");
    for (int i = 0; i < 100 && p.stats().pose_dropped < 10; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const bl::MqttStats st = p.stats();
    EXPECT_FALSE(st.connected);
    EXPECT_EQ(st.pose_dropped, 10u);
    EXPECT_EQ(st.pose_published, 0u);
    EXPECT_EQ(st.impacts_pending, 3u);
    EXPECT_EQ(st.impacts_dropped, 2u);
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(3));
}

TEST(MqttPublisher, GivenTlsFilesWithoutMqttsOrAnUnreadableCaThenRefusedAtStart) {
  bl::MqttSettings s;
  s.endpoint.host = "127.0.0.1";
  s.crane_id = "unit-test";
  s.ca_file = "/nonexistent/ca.pem";
  EXPECT_THROW(bl::MqttPublisher{s}, std::runtime_error);  // mqtt:// with a CA file
  s.endpoint.tls = true;
  try {
    bl::MqttPublisher p(s);
    FAIL() << "an unreadable CA file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--mqtt-cafile"), std::string::npos) << e.what();
  }
}
