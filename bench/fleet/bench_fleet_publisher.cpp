// N cranes' telemetry from one process (issue 27, docs/performance.md
// "fleet"): N of the client's own publishers (live::MqttPublisher, or
// live::SparkplugPublisher with --sparkplug), each fed by replayed estimates
// (an A.csv of `boomsense replay`: time_s,q2_deg,q3_deg) at the pose rate,
// the units' message once a second, as N boomsense-clients would publish.
// Each crane starts at another row of the file. Prints one line at the end:
//   fleet: cranes N pose_hz H seconds S offered O published P dropped D units U
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "boomsense/cli/parse_error.hpp"
#include "boomsense/live/mqtt_publisher.hpp"
#include "boomsense/live/sparkplug_publisher.hpp"
#include "boomsense/live/telemetry.hpp"

namespace bl = boomsense::live;

namespace {

struct Estimate {
  double t_s, q2_deg, q3_deg;
};

std::vector<Estimate> read_angles(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::string line;
  std::getline(in, line);
  if (line != "time_s,q2_deg,q3_deg") throw std::runtime_error(path + ": not an A.csv (header " + line + ")");
  std::vector<Estimate> out;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    Estimate e{};
    char c1 = 0, c2 = 0;
    if (!(s >> e.t_s >> c1 >> e.q2_deg >> c2 >> e.q3_deg) || c1 != ',' || c2 != ',')
      throw std::runtime_error(path + ": bad line " + line);
    out.push_back(e);
  }
  if (out.empty()) throw std::runtime_error(path + ": no estimates");
  return out;
}

bl::Snapshot snapshot_of(const Estimate& e, double now_s, int crane) {
  bl::Snapshot s;
  s.now_s = now_s;
  s.estimate.valid = true;
  s.estimate.t_s = now_s;
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  s.estimate.q.q1_rad = 10.0 * crane * kDeg;
  s.estimate.q.q2_rad = e.q2_deg * kDeg;
  s.estimate.q.q3_rad = e.q3_deg * kDeg;
  s.estimate.q.q4_m = 2.0;
  s.estimate.tool_m = {4.0, 1.0, 2.5};
  s.reference = s.estimate;
  for (int u = 1; u <= 6; ++u) {
    bl::UnitStatus v;
    v.unit = u;
    v.serial = static_cast<uint32_t>(1193045 + u);
    v.seen = true;
    v.stale = false;
    v.frames = 1000;
    v.rate_hz = 1000;
    v.temp_degC = 24;
    s.units.push_back(v);
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_fleet_publisher: N cranes' MQTT telemetry from replayed estimates"};
  int port = 1883, cranes = 10;
  double pose_hz = 20, seconds = 20;
  std::string angles, sparkplug;
  app.add_option("--port", port, "broker port on 127.0.0.1")->required();
  app.add_option("--cranes", cranes)->check(CLI::Range(1, 2000));
  app.add_option("--pose-hz", pose_hz)->check(CLI::Range(0.1, 1000.0));
  app.add_option("--seconds", seconds)->check(CLI::Range(1.0, 3600.0));
  app.add_option("--angles", angles, "A.csv of boomsense replay")->required();
  app.add_option("--sparkplug", sparkplug, "Sparkplug B in this group instead of the JSON topics");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return boomsense::cli::exit_for(app, e, "bench_fleet_publisher");  // one line, exit 2
  }
  try {
    const std::vector<Estimate> est = read_angles(angles);
    std::vector<std::unique_ptr<bl::MqttPublisher>> json;
    std::vector<std::unique_ptr<bl::SparkplugPublisher>> spb;
    for (int i = 0; i < cranes; ++i) {
      bl::MqttSettings st;
      st.endpoint.host = "127.0.0.1";
      st.endpoint.port = port;
      st.crane_id = fmt::format("fleet-{:03}", i);
      if (sparkplug.empty())
        json.push_back(std::make_unique<bl::MqttPublisher>(st));
      else
        spb.push_back(std::make_unique<bl::SparkplugPublisher>(st, bl::SparkplugSettings{sparkplug, ""}));
    }
    // Let every publisher connect (and a Sparkplug node send its births).
    std::this_thread::sleep_for(std::chrono::seconds(2));
    fmt::print("running\n");  // the driver starts its CPU counters here
    std::fflush(stdout);
    using Clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / pose_hz));
    const auto start = Clock::now();
    auto next = start;
    auto next_units = start;
    uint64_t offered = 0, ticks = 0;
    while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
      std::this_thread::sleep_until(next);
      next += period;
      const double now_s =
          std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
      const bool units_due = Clock::now() >= next_units;
      if (units_due) next_units += std::chrono::seconds(1);
      for (int i = 0; i < cranes; ++i) {
        const Estimate& e = est[(ticks + static_cast<uint64_t>(i) * 37) % est.size()];
        const bl::Snapshot s = snapshot_of(e, now_s, i);
        if (sparkplug.empty()) {
          json[static_cast<size_t>(i)]->publish_pose(bl::pose_payload(s));
          if (units_due) json[static_cast<size_t>(i)]->publish_units(bl::units_payload(s));
        } else {
          spb[static_cast<size_t>(i)]->publish_pose(s);
          if (units_due) spb[static_cast<size_t>(i)]->publish_units(s);
        }
        ++offered;
      }
      ++ticks;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last payloads leave
    const double window_s = std::chrono::duration<double>(Clock::now() - start).count();
    uint64_t published = 0, dropped = 0, units = 0, connected = 0;
    // Both publishers count the same way; a Sparkplug node is up once born.
    auto add = [&](const auto& st, bool up) {
      published += st.pose_published;
      dropped += st.pose_dropped;
      units += st.units_published;
      connected += up ? 1 : 0;
    };
    for (const auto& p : json) add(p->stats(), p->stats().connected);
    for (const auto& p : spb) add(p->stats(), p->stats().born);
    fmt::print("fleet: cranes {} pose_hz {:g} seconds {:g} offered {} published {} dropped {} units {} connected {} "
               "estimates {} window_s {:.3f}\n",
               cranes, pose_hz, seconds, offered, published, dropped, units, connected, est.size(), window_s);
    std::fflush(stdout);
    json.clear();
    spb.clear();
    return 0;
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_fleet_publisher: {}\n", e.what());
    return 1;
  }
}
