// Clock alignment of a client's recording against the frames' true sample
// times, with and without the recording's `# path` lines (the client's
// measured minimum path delays, INTERFACES section 2): how well units on
// different network paths line up.
//   bench_timing_paths RECORDING.tsv TRUTH.tsv... [--warmup-s S]
// TRUTH files are boomsense-replay-bytes --log files (index serial usec
// write_time_us hex). A generated frame's counter is its index / rate, so its
// true sample time is counter + the unit's start offset, the smallest
// (write time - counter) of its log: the replayer never writes early, and a
// later write is part of the path (as a real unit's USB delay is).
// The alignment is what the pipeline runs, live and in replay: one online
// timing::ClockAligner per unit, a `# path` line applying from where it stands.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "boomsense/protocol/recording.hpp"
#include "boomsense/timing/clock_aligner.hpp"
#include "boomsense/timing/error_stats.hpp"

namespace bt = boomsense::timing;
namespace bp = boomsense::protocol;

namespace {

struct Truth {
  int64_t offset_us = std::numeric_limits<int64_t>::max();  // min(write - counter)
};

struct Unit {
  bt::ClockAligner with_path, without;
  int64_t path_us = -1;
  int64_t first_true_us = -1;
  std::vector<double> e_with, e_without;
};

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_timing_paths RECORDING.tsv TRUTH.tsv... [--warmup-s S]\n");
    return 2;
  }
  double warmup_s = 10.0;
  std::vector<std::string> truth_files;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--warmup-s" && i + 1 < argc)
      warmup_s = std::stod(argv[++i]);
    else
      truth_files.push_back(a);
  }
  std::map<uint32_t, Truth> truth;
  for (const auto& f : truth_files) {
    std::ifstream in(f);
    if (!in) throw std::runtime_error(f + ": cannot open");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      uint64_t index = 0;
      uint32_t serial = 0, usec = 0;
      int64_t write_us = 0;
      ls >> index >> serial >> usec >> write_us;
      Truth& t = truth[serial];
      t.offset_us = std::min(t.offset_us, write_us - static_cast<int64_t>(usec));
    }
  }
  std::map<uint32_t, Unit> units;
  bp::RecordingReader reader(argv[1]);
  reader.set_path_delay_sink([&](const bp::PathDelayComment& c) {
    Unit& u = units[c.serial];
    u.path_us = c.min_delay_us;
    u.with_path.set_min_delay_s(static_cast<double>(c.min_delay_us) * 1e-6);
  });
  uint64_t rows = 0;
  while (auto row = reader.next()) {
    const auto t = truth.find(row->frame.serial);
    if (t == truth.end()) continue;
    Unit& u = units[row->frame.serial];
    const int64_t true_us = t->second.offset_us + static_cast<int64_t>(row->frame.device_us);
    const int64_t a = u.with_path.push(row->frame.device_us, row->recv_time_us);
    const int64_t b = u.without.push(row->frame.device_us, row->recv_time_us);
    if (u.first_true_us < 0) u.first_true_us = true_us;
    ++rows;
    if (static_cast<double>(true_us - u.first_true_us) < warmup_s * 1e6) continue;
    u.e_with.push_back(static_cast<double>(a - true_us) * 1e-3);
    u.e_without.push_back(static_cast<double>(b - true_us) * 1e-3);
  }
  std::printf(
      "| unit serial | path N (us) | without `# path`: mean | max abs | with `# path`: mean | RMSE | max abs |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  std::vector<double> mean_with, mean_without;
  double worst_with = 0;
  for (const auto& [serial, u] : units) {
    if (u.e_with.empty()) continue;
    const auto w = bt::compute_error_stats(u.e_with);
    const auto o = bt::compute_error_stats(u.e_without);
    std::printf("| %u | %lld | %.4f | %.4f | %.4f | %.4f | %.4f |\n", serial, static_cast<long long>(u.path_us), o.mean,
                o.max_abs, w.mean, w.rmse, w.max_abs);
    mean_with.push_back(w.mean);
    mean_without.push_back(o.mean);
    worst_with = std::max(worst_with, w.max_abs);
  }
  if (mean_with.empty() && rows > 0)
    throw std::runtime_error("all " + std::to_string(rows) + " rows of the truth files' units fall in the first " +
                             std::to_string(warmup_s) + " s (the warm-up left out): record longer");
  if (mean_with.empty()) throw std::runtime_error("no unit of the truth files in the recording");
  const auto spread = [](const std::vector<double>& v) {
    return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
  };
  std::printf(
      "\n%llu rows; errors in ms (aligned - true sample time), after %.0f s. Spread of the unit means "
      "(mutual misalignment): without `# path` %.4f ms, with %.4f ms; worst |error| with: %.4f ms\n",
      static_cast<unsigned long long>(rows), warmup_s, spread(mean_without), spread(mean_with), worst_with);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_timing_paths: error: %s\n", e.what());
  return 1;
}
