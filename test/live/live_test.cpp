// The live side of boomsense-client: latency histogram, candump follower,
// page server (real loopback sockets) and the views of a snapshot.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "boomsense/can/candump.hpp"
#include "boomsense/can/reference.hpp"
#include "boomsense/live/can_follower.hpp"
#include "boomsense/live/http_server.hpp"
#include "boomsense/live/live_estimator.hpp"
#include "boomsense/live/live_side.hpp"
#include "boomsense/live/page.hpp"
#include "boomsense/live/page_payload.hpp"
#include "boomsense/live/rate_schedule.hpp"
#include "boomsense/live/terminal_text.hpp"
#include "boomsense/live/terminal_view.hpp"
#include "synthetic_calibration.hpp"

namespace bl = boomsense::live;
constexpr double kPi = 3.14159265358979323846;

namespace {

in_addr loopback() {
  in_addr a{};
  a.s_addr = htonl(INADDR_LOOPBACK);
  return a;
}

int connect_to(uint16_t port, int rcvbuf = 0) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (rcvbuf > 0) setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  to.sin_addr = loopback();
  EXPECT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to), 0);
  return fd;
}

// Reads until `needle` is in the text or `timeout_ms` passes.
std::string read_until(int fd, const std::string& needle, int timeout_ms) {
  std::string text;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (text.find(needle) == std::string::npos && std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    char buffer[4096];
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    text.append(buffer, static_cast<size_t>(n));
  }
  return text;
}

void send_text(int fd, const std::string& text) {
  ASSERT_EQ(::send(fd, text.data(), text.size(), MSG_NOSIGNAL), static_cast<ssize_t>(text.size()));
}

}  // namespace

TEST(RateSchedule, GivenLateTurnsThenThePhaseIsKeptAndAfterAStallItRestartsFromNow) {
  boomsense::live::RateSchedule s(50'000);
  EXPECT_TRUE(s.take(1'000'000));  // the first turn is due
  EXPECT_FALSE(s.take(1'049'999));
  EXPECT_TRUE(s.take(1'060'000));   // 10 ms late: the next stays at 1.100 s
  EXPECT_FALSE(s.due(1'099'999));
  EXPECT_TRUE(s.take(1'100'000));
  // A stall of three periods: one turn now, then a period from now, no burst.
  EXPECT_TRUE(s.take(1'300'000));
  EXPECT_FALSE(s.take(1'300'001));
  EXPECT_FALSE(s.due(1'349'999));
  EXPECT_TRUE(s.due(1'350'000));
  // due() alone does not move it; advance() does.
  EXPECT_TRUE(s.due(1'350'000));
  s.advance(1'350'000);
  EXPECT_FALSE(s.due(1'350'000));
  EXPECT_EQ(s.period_us(), 50'000);
}

TEST(LatencyHistogram, GivenKnownLatenciesWhenAskedForQuantilesThenBinEdgesBracketThem) {
  bl::LatencyHistogram h;
  for (int i = 0; i < 98; ++i) h.add_us(100);
  h.add_us(1500);
  h.add_us(250'000);  // beyond the bins: overflow, still the max
  EXPECT_EQ(h.count(), 100u);
  EXPECT_DOUBLE_EQ(h.quantile_us(0.5), 110.0);
  EXPECT_DOUBLE_EQ(h.quantile_us(0.99), 1510.0);
  EXPECT_DOUBLE_EQ(h.quantile_us(1.0), 250'000.0);
  EXPECT_DOUBLE_EQ(h.max_us(), 250'000.0);
}

TEST(CandumpFollower, GivenLinesSplitAnywhereWhenFedThenEveryReferenceMessageDecodedOnce) {
  const boomsense::crane::JointState truth{0.1, 0.5, -0.7, 2.345};
  const auto payload = boomsense::can::encode_reference_payload({}, truth);
  boomsense::can::CanFrame frame;
  frame.t_us = 1'700'000'000'123'456;
  frame.id = 0x0CFF1080;
  frame.extended = true;
  frame.len = 8;
  std::copy(payload.begin(), payload.end(), frame.data.begin());
  const std::string ecu = boomsense::can::format_candump_line(frame, "can0") + "\n";
  const std::string text = ecu + "(1700000000.200000) can0 0CF00400#0102030405060708\nnot candump\n" + ecu;
  bl::CandumpFollower f;
  std::vector<boomsense::crane::JointReference> out;
  for (size_t i = 0; i < text.size(); i += 7) f.feed(std::string_view(text).substr(i, 7), out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].t_s, 1'700'000'000.123456, 1e-6);
  EXPECT_NEAR(out[0].q.q2_rad, 0.5, 1e-4);
  EXPECT_NEAR(out[0].q.q3_rad, -0.7, 1e-4);
  EXPECT_NEAR(out[0].q.q4_m, 2.345, 1e-3);
  EXPECT_EQ(f.bad_lines(), 1u);
  EXPECT_EQ(f.stats().ignored, 1u);
}

TEST(HttpServer, GivenAPageWhenFetchedThenServedWithLengthAndUnknownPathIs404) {
  bl::HttpServer server(loopback(), 0, "<html>hello page</html>");
  int fd = connect_to(server.port());
  send_text(fd, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
  const std::string page = read_until(fd, "</html>", 2000);
  EXPECT_NE(page.find("200 OK"), std::string::npos);
  EXPECT_NE(page.find("Content-Length: 23"), std::string::npos);
  EXPECT_NE(page.find("hello page"), std::string::npos);
  ::close(fd);
  fd = connect_to(server.port());
  send_text(fd, "GET /nothing HTTP/1.1\r\n\r\n");
  EXPECT_NE(read_until(fd, "not found", 2000).find("404"), std::string::npos);
  ::close(fd);
}

namespace {
// Whether the server closed `fd` within `timeout_ms` (recv returns 0).
bool closed_within(int fd, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    char buffer[4096];
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) return true;
  }
  return false;
}
}  // namespace

TEST(HttpRoute, GivenHeadBareLfAndOtherMethodsThenRoutedByTheRequestLineAlone) {
  bool head = true;
  EXPECT_EQ(bl::route_http_request("GET /state HTTP/1.1\r\n\r\n", 8192, &head), bl::HttpRoute::kState);
  EXPECT_FALSE(head);
  EXPECT_EQ(bl::route_http_request("HEAD /state HTTP/1.1\r\n\r\n", 8192, &head), bl::HttpRoute::kState);
  EXPECT_TRUE(head);
  // Lines ending in a bare LF end the header too (it used to wait for the idle timeout).
  EXPECT_EQ(bl::route_http_request("GET /metrics HTTP/1.0\n\n"), bl::HttpRoute::kMetrics);
  EXPECT_EQ(bl::route_http_request("GET / HTTP/1.0\nHost: x\n\n"), bl::HttpRoute::kPage);
  EXPECT_EQ(bl::route_http_request("GET / HTTP/1.0\r\nHost: x\n\r\n"), bl::HttpRoute::kPage);
  EXPECT_EQ(bl::route_http_request("GET / HTTP/1.0\nHost: x\n"), bl::HttpRoute::kIncomplete);
  EXPECT_EQ(bl::route_http_request("POST / HTTP/1.1\r\n\r\n", 8192, &head), bl::HttpRoute::kMethodNotAllowed);
  EXPECT_FALSE(head);
}

TEST(HttpServer, GivenHeadAndPostThenHeadGetsTheHeaderOnlyAnd405SaysAllow) {
  bl::HttpServer server(loopback(), 0, "<html>hello page</html>");
  int fd = connect_to(server.port());
  send_text(fd, "HEAD / HTTP/1.1\r\n\r\n");
  std::string got = read_until(fd, "\r\n\r\n", 2000);
  EXPECT_NE(got.find("200 OK"), std::string::npos);
  EXPECT_NE(got.find("Content-Length: 23"), std::string::npos);
  EXPECT_TRUE(closed_within(fd, 2000)) << "HEAD: closed after the header, no body";
  ::close(fd);
  fd = connect_to(server.port());
  send_text(fd, "DELETE /state HTTP/1.1\r\n\r\n");
  got = read_until(fd, "only", 2000);
  EXPECT_NE(got.find("405 Method Not Allowed"), std::string::npos);
  EXPECT_NE(got.find("\r\nAllow: GET, HEAD\r\n"), std::string::npos);
  ::close(fd);
  fd = connect_to(server.port());
  send_text(fd, "GET / HTTP/1.0\n\n");
  EXPECT_NE(read_until(fd, "</html>", 2000).find("hello page"), std::string::npos) << "bare LF answered";
  ::close(fd);
}

TEST(HttpServer, GivenConnectionsThatSendNothingWhenTheIdleTimeoutPassesThenTheyAreClosedAndTheSlotsFree) {
  bl::HttpServer server(loopback(), 0, "<html>p</html>", 300);
  std::vector<int> idle;
  for (size_t i = 0; i < bl::HttpServer::kMaxConnections; ++i) idle.push_back(connect_to(server.port()));
  // Beyond the limit: served once an idle one is closed or makes room.
  const int stream = connect_to(server.port());
  send_text(stream, "GET /events HTTP/1.1\r\n\r\n");
  // Half a request, then silence: idle too.
  send_text(idle[0], "GET / HTTP/1.1\r\n");
  for (int fd : idle) EXPECT_TRUE(closed_within(fd, 3000));
  // A freed slot served the event stream, which outlives the timeout while
  // it waits for snapshots.
  EXPECT_NE(read_until(stream, "retry:", 3000).find("text/event-stream"), std::string::npos);
  EXPECT_FALSE(closed_within(stream, 800));
  server.publish(R"({"n":1})");
  EXPECT_NE(read_until(stream, "{\"n\":1}", 2000).find("{\"n\":1}"), std::string::npos);
  EXPECT_GE(server.stats().timed_out + server.stats().evicted, bl::HttpServer::kMaxConnections);
  for (int fd : idle) ::close(fd);
  ::close(stream);
}

TEST(HttpServer, GivenTheLimitHeldBySilentConnectionsWhenAnotherAsksThenTheOldestMakesRoomAndItIsServedAtOnce) {
  bl::HttpServer server(loopback(), 0, "<html>p</html>");  // the 10 s timeout: nothing times out here
  std::vector<int> silent;
  for (size_t i = 0; i < bl::HttpServer::kMaxConnections; ++i) silent.push_back(connect_to(server.port()));
  for (int i = 0; i < 400 && server.stats().connections < bl::HttpServer::kMaxConnections; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(server.stats().connections, bl::HttpServer::kMaxConnections);
  const auto t0 = std::chrono::steady_clock::now();
  const int fd = connect_to(server.port());
  send_text(fd, "GET / HTTP/1.1\r\n\r\n");
  EXPECT_NE(read_until(fd, "</html>", 2000).find("200 OK"), std::string::npos);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  EXPECT_TRUE(closed_within(silent[0], 1000)) << "the oldest silent connection was not the one closed";
  EXPECT_EQ(server.stats().evicted, 1u);
  EXPECT_EQ(server.stats().timed_out, 0u);
  for (int s : silent) ::close(s);
  ::close(fd);
}

TEST(HttpServer, GivenAnEventStreamWhenSnapshotsArePublishedThenEachArrivesAsSseData) {
  bl::HttpServer server(loopback(), 0, "x");
  const int fd = connect_to(server.port());
  send_text(fd, "GET /events HTTP/1.1\r\n\r\n");
  EXPECT_NE(read_until(fd, "retry:", 2000).find("text/event-stream"), std::string::npos);
  server.publish(R"({"n":1})");
  EXPECT_NE(read_until(fd, "data: {\"n\":1}\n\n", 2000).find("data: {\"n\":1}\n\n"), std::string::npos);
  server.publish(R"({"n":2})");
  EXPECT_NE(read_until(fd, "{\"n\":2}", 2000).find("{\"n\":2}"), std::string::npos);
  ::close(fd);
}

TEST(HttpServer, GivenABrowserThatNeverReadsWhenManySnapshotsArePublishedThenPublishStaysFastAndFramesAreDropped) {
  bl::HttpServer server(loopback(), 0, "x");
  const int stuck = connect_to(server.port(), 4096);
  send_text(stuck, "GET /events HTTP/1.1\r\n\r\n");
  const int healthy = connect_to(server.port());
  send_text(healthy, "GET /events HTTP/1.1\r\n\r\n");
  read_until(healthy, "retry:", 2000);
  const std::string big(20'000, 'a');
  const auto t0 = std::chrono::steady_clock::now();
  double worst_ms = 0;
  for (int i = 0; i < 400; ++i) {
    const auto a = std::chrono::steady_clock::now();
    server.publish("{\"pad\":\"" + big + "\",\"i\":" + std::to_string(i) + "}");
    worst_ms =
        std::max(worst_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
    std::this_thread::sleep_for(std::chrono::microseconds(500));
    if (i % 20 == 0) read_until(healthy, "\"i\":" + std::to_string(i) + "}", 1000);  // the healthy page keeps up
  }
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // A publish() that waited for the stuck browser would wait until its idle
  // timeout (10 s); the bound is far below that and far above a thread
  // preempted on a loaded machine or slowed by a sanitizer (29 ms seen under
  // TSan at load 12). How fast publish() is belongs to bench/live.
  EXPECT_LT(worst_ms, 500.0) << "publish() must never wait for a browser";
  EXPECT_LT(total_s, 5.0);
  server.publish(R"({"last":1})");
  EXPECT_NE(read_until(healthy, "{\"last\":1}", 2000).find("{\"last\":1}"), std::string::npos)
      << "the healthy stream still receives the newest snapshot";
  // The stuck connection's bounded buffer overflowed: snapshots were dropped.
  EXPECT_GT(server.stats().events_dropped, 0u);
  ::close(stuck);
  ::close(healthy);
}

TEST(HttpServer, GivenAPortInUseWhenStartedThenErrorNamesThePort) {
  bl::HttpServer first(loopback(), 0, "x");
  try {
    bl::HttpServer second(loopback(), first.port(), "x");
    FAIL() << "second bind succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("HTTP port " + std::to_string(first.port())), std::string::npos) << e.what();
  }
}

TEST(Views, GivenASnapshotWhenRenderedThenTerminalAndJsonCarryAnglesUnitsAndImpacts) {
  bl::Snapshot s;
  s.now_s = 1'700'000'000.0;
  s.estimate.valid = true;
  s.estimate.q.q1_rad = kPi / 2;  // slewed a quarter turn: the side view turns with it
  s.estimate.q.q2_rad = 12.34 * kPi / 180;
  s.estimate.q.q3_rad = -45.67 * kPi / 180;
  s.estimate.centre_line_m = {{0.0, 0.0, 1.0}, {0.0, 3.0, 2.0}};
  s.reference.valid = true;
  s.reference.q.q2_rad = 12.0 * kPi / 180;
  s.reference.q.q3_rad = -46.0 * kPi / 180;
  bl::UnitStatus u;
  u.unit = 3;
  u.serial = 1193048;
  u.seen = true;
  u.stale = false;
  u.rate_hz = 1000;
  u.temp_degC = 24.5;
  u.lost = 7;
  u.clock_offset_change_s = 0.0125;
  s.units.push_back(u);
  bl::UnitStatus silent;
  silent.unit = 6;
  s.units.push_back(silent);
  bl::ImpactEstimate i;
  i.t_s = s.now_s - 2.5;
  i.span = 2;
  i.position = 0.25;
  i.at_m = {3.0, 4.0, 1.5};
  i.slew_rad = std::atan2(4.0, 3.0);  // struck with the boom pointing at it: 5 m out
  s.impacts.push_back(i);
  std::string text;
  for (const auto& line : bl::render_terminal(s)) text += line + "\n";
  EXPECT_NE(text.find("12.34 deg"), std::string::npos) << text;
  EXPECT_NE(text.find("-45.67 deg"), std::string::npos) << text;
  EXPECT_NE(text.find("1193048"), std::string::npos) << text;
  EXPECT_NE(text.find("24.50 C"), std::string::npos) << text;
  EXPECT_NE(text.find("--Error--"), std::string::npos) << text;
  EXPECT_NE(text.find("0.34 deg"), std::string::npos) << "error line q2 est - ref\n" << text;
  EXPECT_NE(text.find("90.00 deg"), std::string::npos) << "slew in degrees\n" << text;
  EXPECT_NE(text.find("+12.500 ms"), std::string::npos) << "offset change in ms\n" << text;
  EXPECT_NE(text.find("2.5 s"), std::string::npos) << "impact age from now\n" << text;
  const auto j = nlohmann::json::parse(bl::page_payload(s));
  EXPECT_NEAR(j["estimate"]["q2_deg"].get<double>(), 12.34, 1e-9);
  EXPECT_NEAR(j["estimate"]["q1_deg"].get<double>(), 90.0, 1e-9);
  EXPECT_EQ(j["units"][0]["lost"], 7);
  EXPECT_NEAR(j["units"][0]["clock_offset_change_ms"].get<double>(), 12.5, 1e-9);
  EXPECT_EQ(j["impacts"][0]["span"], 2);
  EXPECT_NEAR(j["impacts"][0]["age_s"].get<double>(), 2.5, 1e-6);
  // The side view: radial distance in the boom's plane, height.
  EXPECT_NEAR(j["impacts"][0]["at"][0].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(j["impacts"][0]["at"][1].get<double>(), 1.5, 1e-9);
  EXPECT_NEAR(j["estimate"]["boom"][1][0].get<double>(), 3.0, 1e-9) << "the point at y = 3 m is 3 m out at q1 = 90 deg";
  EXPECT_EQ(j["estimate"]["quality"]["q1"], "relative");
  EXPECT_EQ(j["estimate"]["q2_extrapolated"], false);
  // Nothing left of the estimate's SI: the impact memory comes from the snapshot.
  s.impacts.clear();
  s.impacts_calibrated = true;
  s.impact_memory_s = 12;
  text.clear();
  for (const auto& line : bl::render_terminal(s)) text += line + "\n";
  EXPECT_NE(text.find("none in the last 12 s"), std::string::npos) << text;
}

TEST(Page, GivenTheBuiltInPageThenItSubscribesToTheEventStream) {
  const std::string page = bl::page_html();
  EXPECT_NE(page.find("new EventSource(\"/events\")"), std::string::npos);
  EXPECT_NE(page.find("id=\"units\""), std::string::npos);
}

TEST(TerminalView, GivenATerminalThatNeverReadsWhenFramesAreShownThenShowNeverWaitsAndTheLastFrameWins) {
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  double worst_ms = 0;
  std::optional<bl::TerminalView> view;
  view.emplace(p[1]);
  const std::string wide(2000, 'x');
  for (int i = 0; i < 200; ++i) {  // 200 x 2 KB: far more than the pipe holds, nobody reads
    const auto a = std::chrono::steady_clock::now();
    view->show({wide, "frame " + std::to_string(i)});
    worst_ms =
        std::max(worst_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
  }
  // A show() that waited for the terminal would wait for good (nobody reads
  // the pipe); the bound only leaves room for preemption and sanitizers.
  EXPECT_LT(worst_ms, 500.0) << "show() must never wait for the terminal";
  // Now read, so the view thread can finish and the destructor returns.
  std::string all;
  std::thread drain([&] {
    char buffer[65536];
    for (ssize_t n; (n = ::read(p[0], buffer, sizeof buffer)) > 0;) all.append(buffer, static_cast<size_t>(n));
  });
  view.reset();
  ::close(p[1]);
  drain.join();
  ::close(p[0]);
  EXPECT_EQ(all.find("\x1b[?25l\x1b[2J"), 0u) << "hidden cursor and one clear first";
  EXPECT_NE(all.find("frame 199\x1b[K\n"), std::string::npos) << "the newest frame is written";
  EXPECT_NE(all.find("\x1b[?25h"), std::string::npos) << "the cursor is shown again at exit";
  EXPECT_LT(all.size(), 100u * 2100u) << "frames not yet written were replaced, not queued";
}

// ---- LiveEstimator, constructed directly on synthetic rows -----------------

namespace {
using boomsense::testing::SyntheticCrane;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

boomsense::calibration_files::PipelineInputs live_inputs(const SyntheticCrane& crane, bool with_pose) {
  boomsense::calibration_files::PipelineInputs in;
  in.crane = crane.config;
  if (with_pose) in.pose = boomsense::testing::calibrate(crane);
  return in;
}
}  // namespace

TEST(LiveEstimator, GivenRowsOfAStillCraneWhenSnapshottedThenEstimateUnitsRatesAndLatencyAreThere) {
  const SyntheticCrane crane;
  boomsense::daemon::ManualClock clock;
  bl::LiveEstimator live(live_inputs(crane, true), clock);
  const auto truth = boomsense::testing::pose_deg(22, -45);
  // GIVEN each unit behind its own server, rows read 100 us after their kernel stamp
  for (const auto& r : crane.rows(3.0, [&](double) { return truth; })) {
    clock.set(r.recv_time_us + 100, r.recv_time_us);
    live.push(static_cast<size_t>(r.frame.serial - crane.config.serial_by_unit.at(1)), r);
  }
  live.set_losses({0, 0, 7, 0, 0, 0});
  const bl::Snapshot s = live.snapshot();
  // THEN the estimate is the pose, with the boom drawn unit 1 -> unit 6
  ASSERT_TRUE(s.estimate.valid);
  EXPECT_NEAR(s.estimate.q.q2_rad, truth.q2_rad, 0.05 * kPi / 180);
  EXPECT_NEAR(s.estimate.q.q3_rad, truth.q3_rad, 0.05 * kPi / 180);
  EXPECT_DOUBLE_EQ(s.estimate.q.q4_m, 2.0) << "no reference: the default extension";
  EXPECT_GE(s.estimate.centre_line_m.size(), 7u);
  // The contract's tool point is the chain's with these joints, in the base frame.
  const Eigen::Vector3d tool = live.pipeline().kinematics().tip(s.estimate.q).translation();
  EXPECT_NEAR((s.estimate.tool_m - tool).norm(), 0.0, 1e-12);
  EXPECT_EQ(s.estimate.quality.q2, bl::JointQuality::kOk);
  EXPECT_EQ(s.estimate.quality.q1, bl::JointQuality::kRelative);
  EXPECT_EQ(s.estimate.quality.q4, bl::JointQuality::kAssumed);
  EXPECT_FALSE(s.reference.valid);
  EXPECT_TRUE(s.pose_calibrated);
  EXPECT_FALSE(s.impacts_calibrated);
  // every unit seen at 1 kHz, the loss of its server attached
  ASSERT_EQ(s.units.size(), 6u);
  for (const auto& u : s.units) {
    EXPECT_TRUE(u.seen) << u.unit;
    EXPECT_FALSE(u.stale) << u.unit;
    EXPECT_NEAR(u.rate_hz, 1000.0, 2.0) << u.unit;
  }
  EXPECT_EQ(s.units[2].lost, 7u);
  EXPECT_EQ(s.rows, 18000u);
  // every published angle counted once, 100 us after the stamp of the row that completed it
  EXPECT_EQ(s.latency.count, s.angle_outputs);
  EXPECT_GT(s.angle_outputs, 250u);
  EXPECT_NEAR(s.latency.p50_s, 110e-6, 11e-6) << "100 us falls in the 100..110 us bin";
  // WHEN a second passes without frames THEN the units are stale, and so are the joints
  clock.advance_us(1'500'000);
  const bl::Snapshot later = live.snapshot();
  EXPECT_TRUE(later.units[0].stale);
  EXPECT_EQ(later.estimate.quality.q1, bl::JointQuality::kStale);
  EXPECT_EQ(later.estimate.quality.q2, bl::JointQuality::kStale);
  EXPECT_EQ(later.estimate.quality.q3, bl::JointQuality::kStale);
  EXPECT_EQ(live.estimate_at(clock.realtime_us()).quality.q3, bl::JointQuality::kStale);
}

TEST(LiveEstimator, GivenOneUnitSilentThenOnlyTheJointsComputedFromItAreStale) {
  const SyntheticCrane crane;
  boomsense::daemon::ManualClock clock;
  bl::LiveEstimator live(live_inputs(crane, true), clock);
  const uint32_t unit3 = crane.config.serial_by_unit.at(3), unit4 = crane.config.serial_by_unit.at(4);
  const int64_t silent_from_us = crane.epoch_us + 1'500'000;
  // GIVEN 3 s of rows in which unit 3 falls silent after 1.5 s (eq. 6: q3 only)
  for (const auto& r : crane.rows(3.0, [](double) { return boomsense::testing::pose_deg(22, -45); })) {
    clock.set(r.recv_time_us, r.recv_time_us);
    if (r.frame.serial == unit3 && r.recv_time_us > silent_from_us) continue;
    live.push(0, r);
  }
  bl::PoseEstimate e = live.estimate_at(clock.realtime_us());
  ASSERT_TRUE(e.valid);
  EXPECT_EQ(e.quality.q3, bl::JointQuality::kStale);
  EXPECT_EQ(e.quality.q2, bl::JointQuality::kOk) << "q2 (eq. 5) takes units 4 and 5 only";
  EXPECT_EQ(e.quality.q1, bl::JointQuality::kRelative);
  // AND unit 4 silent too: q2 as well; the slew unit (5) still streams
  bl::LiveEstimator second(live_inputs(crane, true), clock);
  for (const auto& r : crane.rows(3.0, [](double) { return boomsense::testing::pose_deg(22, -45); })) {
    clock.set(r.recv_time_us, r.recv_time_us);
    if ((r.frame.serial == unit3 || r.frame.serial == unit4) && r.recv_time_us > silent_from_us) continue;
    second.push(0, r);
  }
  e = second.estimate_at(clock.realtime_us());
  EXPECT_EQ(e.quality.q2, bl::JointQuality::kStale);
  EXPECT_EQ(e.quality.q3, bl::JointQuality::kStale);
  EXPECT_EQ(e.quality.q1, bl::JointQuality::kRelative);
}

TEST(LiveEstimator, GivenACanReferenceThenTheSnapshotCarriesItAndTheEstimateUsesItsExtension) {
  const SyntheticCrane crane;
  boomsense::daemon::ManualClock clock;
  bl::LiveEstimator live(live_inputs(crane, true), clock);
  boomsense::crane::JointReference ref;
  ref.t_s = static_cast<double>(crane.epoch_us) * 1e-6;
  ref.q = boomsense::testing::pose_deg(21, -44);
  ref.q.q4_m = 3.4;
  live.push_reference(ref);
  for (const auto& r : crane.rows(1.5, [](double) { return boomsense::testing::pose_deg(22, -45); })) {
    clock.set(r.recv_time_us, r.recv_time_us);
    live.push(0, r);
  }
  const bl::Snapshot s = live.snapshot();
  ASSERT_TRUE(s.reference.valid);
  EXPECT_NEAR(s.reference.q.q2_rad, ref.q.q2_rad, 1e-12);
  EXPECT_DOUBLE_EQ(s.reference.q.q4_m, 3.4);
  EXPECT_EQ(s.reference_samples, 1u);
  ASSERT_TRUE(s.estimate.valid);
  EXPECT_DOUBLE_EQ(s.estimate.q.q4_m, 3.4);
  // The reference is 1.5 s old: q4 is no longer the ECU's.
  EXPECT_EQ(s.estimate.quality.q4, bl::JointQuality::kAssumed);
  ref.t_s = static_cast<double>(clock.realtime_us()) * 1e-6 - 0.1;
  live.push_reference(ref);
  EXPECT_EQ(live.snapshot().estimate.quality.q4, bl::JointQuality::kReference);
}

TEST(LiveEstimator, GivenNoPoseCalibrationThenNoEstimateIsPublishedButUnitsAre) {
  const SyntheticCrane crane;
  boomsense::daemon::ManualClock clock;
  bl::LiveEstimator live(live_inputs(crane, false), clock);
  for (const auto& r : crane.rows(0.5, [](double) { return boomsense::testing::pose_deg(22, -45); })) {
    clock.set(r.recv_time_us, r.recv_time_us);
    live.push(0, r);
  }
  const bl::Snapshot s = live.snapshot();
  EXPECT_FALSE(s.estimate.valid);
  EXPECT_FALSE(s.pose_calibrated);
  EXPECT_EQ(s.latency.count, 0u);
  EXPECT_TRUE(s.units[4].seen);
  std::string text;
  for (const auto& line : bl::render_terminal(s)) text += line + "\n";
  EXPECT_NE(text.find("no pose.json"), std::string::npos) << text;
}

// ---- LiveSide: the estimator with its CAN source and page, as the client runs it

TEST(LiveSide, GivenAGrowingCandumpFileAndAPageWhenTickedThenTheReferenceReachesThePublishedSnapshot) {
  const auto dir = std::filesystem::temp_directory_path() / ("bs_live_side_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto can_log = dir / "can.log";
  { std::ofstream(can_log) << "# empty so far\n"; }
  boomsense::daemon::ManualClock clock;
  bl::LiveOptions o;
  o.config = BOOMSENSE_CRANE_TOML;
  o.calib = BOOMSENSE_LIVE_CALIB_DIR;
  o.can_log = can_log;
  o.http_port = 0;
  bl::LiveSide side(o, clock);
  ASSERT_TRUE(side.http_port().has_value());
  const int fd = connect_to(*side.http_port());
  send_text(fd, "GET /events HTTP/1.1\r\n\r\n");
  read_until(fd, "retry:", 2000);
  // WHEN the ECU's message is appended to the file and the loop ticks
  const boomsense::crane::JointState q{0.0, 0.5, -0.7, 3.1};
  const auto payload = boomsense::can::encode_reference_payload({}, q);
  boomsense::can::CanFrame frame;
  frame.t_us = clock.realtime_us();
  frame.id = 0x0CFF1080;
  frame.extended = true;
  frame.len = 8;
  std::copy(payload.begin(), payload.end(), frame.data.begin());
  { std::ofstream(can_log, std::ios::app) << boomsense::can::format_candump_line(frame, "can0") << "\n"; }
  side.tick([] { return std::vector<boomsense::client::ServerMetrics>(6); });
  // THEN the page's next event carries the reference
  const std::string events = read_until(fd, "\"reference_samples\":1", 2000);
  EXPECT_NE(events.find("\"reference_samples\":1"), std::string::npos) << events.substr(0, 300);
  EXPECT_NE(events.find("\"q4_m\":3.1"), std::string::npos);
  ::close(fd);
  std::filesystem::remove_all(dir);
}
