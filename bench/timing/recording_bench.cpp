// Clock alignment on a simulator recording against the simulator's truth.
//   bench_timing_recording DIR [--min-delay SERVER=SECONDS]... [--epoch-s S]
// DIR holds recording.tsv and units.json as `boomsense sim` writes them.
// The truth of a frame is inverted from its counter with the unit's drawn
// crystal error and power-on counter (units.json): counter = counter0 +
// t_true (1 + ppm) + poll latency (0..poll_jitter_us, the simulator's default
// 20 us, taken at its mean).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "boomsense/protocol/recording.hpp"
#include "boomsense/timing/clock_aligner.hpp"
#include "boomsense/timing/error_stats.hpp"

namespace bt = boomsense::timing;
namespace bp = boomsense::protocol;

namespace {
struct Unit {
  int unit = 0;
  int server = 0;
  double crystal_ppm = 0.0;
  uint32_t counter0_us = 0;
  bt::CounterUnwrapper unwrap;
  bool first = true;
  int64_t base = 0;  // extended counter value of counter0 on this unwrapping
  std::vector<size_t> rows;
};
}  // namespace

int main(int argc, char** argv) try {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_timing_recording DIR [--min-delay SERVER=SECONDS]... [--epoch-s S]\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::map<int, double> min_delay_s;
  double epoch_s = 1700000000.0;
  double poll_latency_mean_us = 10.0;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string opt = argv[i];
    const std::string val = argv[i + 1];
    if (opt == "--min-delay") {
      const auto eq = val.find('=');
      if (eq == std::string::npos) throw std::runtime_error("--min-delay expects SERVER=SECONDS");
      min_delay_s[std::stoi(val.substr(0, eq))] = std::stod(val.substr(eq + 1));
    } else if (opt == "--epoch-s") {
      epoch_s = std::stod(val);
    } else if (opt == "--poll-latency-us") {
      poll_latency_mean_us = std::stod(val);
    } else {
      throw std::runtime_error("unknown option " + opt);
    }
  }
  std::ifstream units_in(dir + "/units.json");
  if (!units_in) throw std::runtime_error(dir + "/units.json: cannot open");
  const nlohmann::json j = nlohmann::json::parse(units_in);
  std::map<uint32_t, Unit> units;
  for (const auto& ju : j.at("units")) {
    Unit u;
    u.unit = ju.at("unit").get<int>();
    u.server = ju.at("server").get<int>();
    u.crystal_ppm = ju.at("crystal_ppm").get<double>();
    u.counter0_us = ju.at("counter0_us").get<uint32_t>();
    units[ju.at("serial").get<uint32_t>()] = u;
  }

  bp::RecordingReader reader(dir + "/recording.tsv");
  std::vector<uint32_t> serial, dev;
  std::vector<int64_t> recv;
  std::vector<double> truth_us;
  const auto epoch_us = static_cast<int64_t>(std::llround(epoch_s * 1e6));
  while (auto row = reader.next()) {
    auto it = units.find(row->frame.serial);
    if (it == units.end()) continue;
    Unit& u = it->second;
    // Counter -> true time: the first frame's elapsed count is its distance
    // from counter0 modulo 2^32 (sessions start at true time 0).
    const int64_t ext = u.unwrap.unwrap(row->frame.device_us, row->recv_time_us);
    if (u.first) {
      u.first = false;
      u.base = ext - static_cast<int64_t>(static_cast<uint32_t>(row->frame.device_us - u.counter0_us));
    }
    const double elapsed_us = static_cast<double>(ext - u.base) - poll_latency_mean_us;
    u.rows.push_back(serial.size());
    truth_us.push_back(static_cast<double>(epoch_us) + elapsed_us / (1.0 + u.crystal_ppm * 1e-6));
    serial.push_back(row->frame.serial);
    dev.push_back(row->frame.device_us);
    recv.push_back(row->recv_time_us);
  }
  if (serial.empty()) throw std::runtime_error(dir + "/recording.tsv: no frames of the units in units.json");

  std::map<uint32_t, bt::ClockAligner> online_clocks;  // one aligner per unit, on its path's minimum delay
  for (const auto& [s, u] : units) {
    bt::ClockAlignerParams p;
    const auto md = min_delay_s.find(u.server);
    p.min_delay_s = md == min_delay_s.end() ? 0.0 : md->second;
    online_clocks.emplace(s, bt::ClockAligner(p));
  }
  std::vector<int64_t> online(serial.size());
  for (size_t i = 0; i < serial.size(); ++i) online[i] = online_clocks.at(serial[i]).push(dev[i], recv[i]);

  const double t_first_us = truth_us.front();
  std::printf(
      "| unit | server | crystal ppm | est. drift ppm | online mean | online RMSE | online max | offline mean | "
      "offline RMSE | offline max | raw recv max |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  double worst_on = 0.0, worst_off = 0.0;
  std::vector<double> means_on, means_off;
  for (auto& [s, u] : units) {
    if (u.rows.empty()) continue;
    bt::ClockAlignerParams p;
    const auto md = min_delay_s.find(u.server);
    p.min_delay_s = md == min_delay_s.end() ? 0.0 : md->second;
    std::vector<uint32_t> d;
    std::vector<int64_t> r;
    for (size_t i : u.rows) {
      d.push_back(dev[i]);
      r.push_back(recv[i]);
    }
    const auto offline = bt::align_offline(d, r, p);
    std::vector<double> e_on, e_off, e_raw;
    for (size_t k = 0; k < u.rows.size(); ++k) {
      const size_t i = u.rows[k];
      e_off.push_back((static_cast<double>(offline[k]) - truth_us[i]) * 1e-3);
      if (truth_us[i] - t_first_us < 10e6) continue;  // online warm-up
      e_on.push_back((static_cast<double>(online[i]) - truth_us[i]) * 1e-3);
      e_raw.push_back((static_cast<double>(recv[i]) - truth_us[i]) * 1e-3);
    }
    const auto on = bt::compute_error_stats(e_on);
    const auto off = bt::compute_error_stats(e_off);
    const auto raw = bt::compute_error_stats(e_raw);
    std::printf("| %d | %d | %.2f | %.2f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.3f |\n", u.unit, u.server,
                u.crystal_ppm, online_clocks.at(s).estimate().drift_ppm, on.mean, on.rmse, on.max_abs, off.mean,
                off.rmse, off.max_abs, raw.max_abs);
    worst_on = std::max(worst_on, on.max_abs);
    worst_off = std::max(worst_off, off.max_abs);
    means_on.push_back(on.mean);
    means_off.push_back(off.mean);
  }
  const auto spread = [](const std::vector<double>& v) {
    return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
  };
  std::printf(
      "\n%zu frames; errors in ms (estimate - truth), online after 10 s warm-up. Worst max |error|: online %.4f ms, "
      "offline %.4f ms; spread of unit means (mutual misalignment): online %.4f ms, offline %.4f ms\n",
      serial.size(), worst_on, worst_off, spread(means_on), spread(means_off));
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_timing_recording: error: %s\n", e.what());
  return 1;
}
