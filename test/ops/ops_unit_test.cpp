// Unit tests of the operations parts without processes: the Prometheus text
// writer, the client's metrics formatting (MQTT fields a publisher fills),
// the latency histogram's buckets, and the sd_notify wrapper on a real
// AF_UNIX datagram socket with the time as an argument.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "boomsense/client/metrics.hpp"
#include "boomsense/daemon/notify.hpp"
#include "boomsense/daemon/prometheus.hpp"
#include "boomsense/live/channel_metrics.hpp"
#include "boomsense/live/latency_histogram.hpp"

namespace {

using boomsense::daemon::PrometheusText;

TEST(PrometheusText, EscapesLabelValuesAndHelp) {
  PrometheusText m;
  m.family("a_total", PrometheusText::Type::kCounter, "line one\nback\\slash");
  m.sample("a_total", {{"device", "/dev/tty\"x\"\\y\nz"}}, uint64_t{7});
  EXPECT_EQ(m.text(),
            "# HELP a_total line one\\nback\\\\slash\n# TYPE a_total counter\n"
            "a_total{device=\"/dev/tty\\\"x\\\"\\\\y\\nz\"} 7\n");
}

TEST(PrometheusText, NumbersReadBack) {
  EXPECT_EQ(boomsense::daemon::prometheus_number(0.0001), "0.0001");
  EXPECT_EQ(boomsense::daemon::prometheus_number(2.0), "2");
  EXPECT_EQ(boomsense::daemon::prometheus_number(1.0 / 0.0), "+Inf");
  EXPECT_EQ(boomsense::daemon::prometheus_number(-1.0 / 0.0), "-Inf");
  EXPECT_EQ(boomsense::daemon::prometheus_number(std::nan("")), "NaN");
  EXPECT_EQ(std::stod(boomsense::daemon::prometheus_number(1797505778.2246559)), 1797505778.2246559);
}

TEST(PrometheusText, RefusesBadNames) {
  PrometheusText m;
  EXPECT_THROW(m.family("1abc", PrometheusText::Type::kGauge, "x"), std::logic_error);
  EXPECT_THROW(m.sample("a-b", {}, 1.0), std::logic_error);
  EXPECT_THROW(m.sample("ab", {{"le-x", "1"}}, 1.0), std::logic_error);
}

TEST(PrometheusText, HistogramEndsInInfEqualToCount) {
  PrometheusText m;
  m.family("h", PrometheusText::Type::kHistogram, "x");
  m.histogram("h", {}, {0.001, 0.01}, {2, 5}, 0.02, 6);
  EXPECT_EQ(m.text(),
            "# HELP h x\n# TYPE h histogram\nh_bucket{le=\"0.001\"} 2\nh_bucket{le=\"0.01\"} 5\n"
            "h_bucket{le=\"+Inf\"} 6\nh_sum 0.02\nh_count 6\n");
}

TEST(ClientMetrics, MqttFieldsAreZeroUntilAPublisherCounts) {
  namespace bl = boomsense::live;
  boomsense::client::MetricsRegistry r;
  r.set_section("mqtt", [](PrometheusText& m) { bl::write_mqtt_metrics(m, bl::MqttMetrics{}); });
  std::string text = r.exposition();
  EXPECT_NE(text.find("\nboomsense_client_mqtt_connected 0\n"), std::string::npos);
  EXPECT_NE(text.find("\nboomsense_client_mqtt_messages_dropped_total 0\n"), std::string::npos);
  EXPECT_NE(text.find("# TYPE boomsense_client_mqtt_messages_published_total counter\n"), std::string::npos);
  EXPECT_EQ(text.find("boomsense_client_mqtt_messages_published_total{"), std::string::npos);
  // WHEN the loop copies a publisher's figures
  bl::MqttMetrics q;
  q.enabled = true;
  q.connected = true;
  q.connects = 2;
  q.published_by_topic = {{"boomsense/crane1/pose", 25}, {"boomsense/crane1/impact", 1}};
  q.dropped = 3;
  q.impacts_pending = 4;
  r.set_section("mqtt", [q](PrometheusText& m) { bl::write_mqtt_metrics(m, q); });
  text = r.exposition();
  EXPECT_NE(text.find("\nboomsense_client_mqtt_enabled 1\n"), std::string::npos);
  EXPECT_NE(text.find("\nboomsense_client_mqtt_connected 1\n"), std::string::npos);
  EXPECT_NE(text.find("\nboomsense_client_mqtt_connects_total 2\n"), std::string::npos);
  EXPECT_NE(text.find("boomsense_client_mqtt_messages_published_total{topic=\"boomsense/crane1/pose\"} 25\n"),
            std::string::npos);
  EXPECT_NE(text.find("boomsense_client_mqtt_messages_published_total{topic=\"boomsense/crane1/impact\"} 1\n"),
            std::string::npos);
  EXPECT_NE(text.find("\nboomsense_client_mqtt_messages_dropped_total 3\n"), std::string::npos);
  EXPECT_NE(text.find("\nboomsense_client_mqtt_impacts_pending 4\n"), std::string::npos);
}

TEST(ClientMetrics, GivenChannelSectionsThenEachIsWrittenOnceInItsFirstOrderWithItsNewestValues) {
  boomsense::client::MetricsRegistry r;
  const auto gauge = [](const char* name, uint64_t v) {
    return [name, v](PrometheusText& m) { m.scalar(name, PrometheusText::Type::kGauge, "test", v); };
  };
  r.set_section("a", gauge("section_a", 1));
  r.set_section("b", gauge("section_b", 2));
  r.set_section("a", gauge("section_a", 3));  // newer values, same place
  const std::string text = r.exposition(gauge("scrape_extra", 4));
  EXPECT_EQ(text.find("\nsection_a 1\n"), std::string::npos) << text;
  const size_t servers = text.find("# TYPE boomsense_client_datagrams_total counter");
  const size_t a = text.find("\nsection_a 3\n"), b = text.find("\nsection_b 2\n"), x = text.find("\nscrape_extra 4\n");
  ASSERT_NE(servers, std::string::npos);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(x, std::string::npos);
  EXPECT_LT(servers, a);
  EXPECT_LT(a, b);
  EXPECT_LT(b, x);
  EXPECT_EQ(text.find("section_a", a + 2), std::string::npos) << "written once";
}

TEST(ClientMetrics, StatusLineOncePerSecond) {
  boomsense::client::ClientStatusLine line(0);
  std::vector<boomsense::client::ServerStats> stats(2);
  std::vector<boomsense::client::StatusBoard::ServerCounts> counts(2);
  EXPECT_FALSE(line.is_due(999'999));
  ASSERT_TRUE(line.is_due(1'000'000));
  stats[0].frames_recorded = 1000;
  counts[1].lost = 4;
  EXPECT_EQ(line.line(1'000'000, stats, counts),
            "1000 frames/s from 1 of 2 server(s); recorded 1000, lost 4, duplicates 0");
  EXPECT_FALSE(line.is_due(1'500'000));
  stats[0].frames_recorded = 1500;
  EXPECT_EQ(line.line(2'000'000, stats, counts),
            "500 frames/s from 1 of 2 server(s); recorded 1500, lost 4, duplicates 0");
}

TEST(LatencyHistogram, CountBelowIsCumulative) {
  boomsense::live::LatencyHistogram h;
  for (int64_t us : {5, 95, 100, 240, 999, 200'000}) h.add_us(us);
  EXPECT_EQ(h.count_below_us(100), 2u);  // 5 and 95; 100 is in the next bin
  EXPECT_EQ(h.count_below_us(250), 4u);
  EXPECT_EQ(h.count_below_us(1'000), 5u);
  EXPECT_EQ(h.count_below_us(100'000), 5u);  // the overflow bin is only in the count
  EXPECT_EQ(h.count(), 6u);
  EXPECT_DOUBLE_EQ(h.sum_us(), 5 + 95 + 100 + 240 + 999 + 200'000);
}

// A real datagram socket standing in for systemd's notify socket.
class NotifySocket {
 public:
  NotifySocket() {
    path_ = (std::filesystem::temp_directory_path() / ("bs_notify_" + std::to_string(::getpid()))).string();
    ::unlink(path_.c_str());
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    path_.copy(a.sun_path, sizeof a.sun_path - 1);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  }
  ~NotifySocket() {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  std::vector<std::string> drain() {
    std::vector<std::string> out;
    char buffer[4096];
    for (ssize_t n; (n = ::recv(fd_, buffer, sizeof buffer, 0)) > 0;) out.emplace_back(buffer, static_cast<size_t>(n));
    return out;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

TEST(Notifier, NothingWithoutNotifySocket) {
  ::unsetenv("NOTIFY_SOCKET");
  ::setenv("WATCHDOG_USEC", "1000000", 1);
  boomsense::daemon::Notifier n;
  EXPECT_FALSE(n.enabled());
  EXPECT_FALSE(n.watchdog_timeout_us());
  n.ready("x");
  n.watchdog(0);
  EXPECT_EQ(n.watchdog_pings(), 0u);
  ::unsetenv("WATCHDOG_USEC");
}

TEST(Notifier, ReadyStatusAndPingsAtHalfTheTimeout) {
  NotifySocket sock;
  ::setenv("NOTIFY_SOCKET", sock.path().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "1000000", 1);
  ::unsetenv("WATCHDOG_PID");
  boomsense::daemon::Notifier n;  // sd_notify reads NOTIFY_SOCKET at each call: unset at the end
  ASSERT_TRUE(n.enabled());
  ASSERT_EQ(n.watchdog_timeout_us(), 1'000'000);
  n.ready("two\nlines");
  n.status("500 frames/s");
  EXPECT_EQ(sock.drain(), (std::vector<std::string>{"READY=1\nSTATUS=two lines", "STATUS=500 frames/s"}));
  // Loop turns every 0.1 s for 2 s: pings at 0, 0.5, 1.0, 1.5 s (never a
  // gap near the 1 s timeout, never one per turn).
  for (int64_t t_us = 0; t_us < 2'000'000; t_us += 100'000) n.watchdog(t_us);
  EXPECT_EQ(n.watchdog_pings(), 4u);
  EXPECT_EQ(sock.drain(), (std::vector<std::string>(4, "WATCHDOG=1")));
  n.stopping("bye");
  EXPECT_EQ(sock.drain(), (std::vector<std::string>{"STOPPING=1\nSTATUS=bye"}));
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
}

TEST(Notifier, NoPingsForAnotherProcessesWatchdog) {
  NotifySocket sock;
  ::setenv("NOTIFY_SOCKET", sock.path().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "1000000", 1);
  ::setenv("WATCHDOG_PID", "1", 1);  // systemd meant its main process, not this one
  boomsense::daemon::Notifier n;
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("WATCHDOG_PID");
  EXPECT_TRUE(n.enabled());
  EXPECT_FALSE(n.watchdog_timeout_us());
  n.watchdog(0);
  EXPECT_TRUE(sock.drain().empty());
}

}  // namespace
