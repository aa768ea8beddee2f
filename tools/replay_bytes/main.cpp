// boomsense-replay-bytes: plays a raw byte file, or a generated IMU frame
// stream, into a pseudo-terminal at a given rate; boomsense-server reads the
// pty through the --link path. See docs/acquisition.md.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <vector>

#include "boomsense/replay/pty.hpp"
#include "boomsense/replay/stream.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

int64_t now_us(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

// Sleeps until CLOCK_MONOTONIC reaches `deadline_us` (or a signal stops us).
void sleep_until_us(int64_t deadline_us) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_us / 1'000'000);
  ts.tv_nsec = static_cast<long>((deadline_us % 1'000'000) * 1000);
  while (!g_stop && clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
}

void sleep_s(double seconds) { sleep_until_us(now_us(CLOCK_MONOTONIC) + static_cast<int64_t>(seconds * 1e6)); }

struct Options {
  std::string link;
  std::string input;
  uint64_t generate = 0;
  bool forever = false;
  std::string serial_text = "0x123456";
  double rate_hz = 1000.0;
  size_t chunk_frames = 1;
  uint64_t faults_every = 0;
  uint32_t seed = 1;
  uint64_t unplug_after = 0;
  uint64_t power_cycle_after = 0;
  double unplug_for_s = 1.0;
  double start_delay_s = 0.0;
  double linger_s = 1.0;
  std::string log;
};

uint32_t parse_serial(const std::string& text) {
  size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(text, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || v > 0xFFFFFFul) throw std::runtime_error("--serial '" + text + "' is not a 24-bit number");
  return static_cast<uint32_t>(v);
}

std::string hex(const uint8_t* bytes, size_t n) {
  std::string s;
  for (size_t i = 0; i < n; ++i) s += fmt::format("{:02x}", static_cast<unsigned>(bytes[i]));
  return s;
}

int run(const Options& o) {
  using namespace boomsense;
  if (o.input.empty() == (o.generate == 0 && !o.forever))
    throw std::runtime_error("give exactly one of --input FILE or --generate N (or --forever)");
  if (!(o.rate_hz >= 0.0)) throw std::runtime_error("--rate-hz must be >= 0");
  if (o.chunk_frames == 0) throw std::runtime_error("--chunk-frames must be >= 1");
  const uint32_t serial = parse_serial(o.serial_text);

  std::vector<uint8_t> file_bytes;
  if (!o.input.empty()) {
    std::ifstream in(o.input, std::ios::binary);
    if (!in) throw std::runtime_error(o.input + ": cannot open");
    file_bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> log(nullptr, &std::fclose);
  if (!o.log.empty()) {
    log.reset(std::fopen(o.log.c_str(), "wx"));  // never overwrite
    if (!log) throw std::runtime_error(o.log + ": cannot create (exists?)");
    std::fprintf(log.get(), "# index\tserial\tusec\twrite_time_us\tframe_hex\n");
  }

  replay::Pty pty(o.link);
  std::fprintf(stderr, "boomsense-replay-bytes: %s -> %s\n", o.link.c_str(), pty.slave_path().c_str());
  if (o.start_delay_s > 0) sleep_s(o.start_delay_s);

  const double period_us = o.rate_hz > 0 ? 1e6 * static_cast<double>(o.chunk_frames) / o.rate_hz : 0.0;
  int64_t start_us = now_us(CLOCK_MONOTONIC);
  uint64_t tick = 0;
  uint64_t dropped_chunks = 0;
  std::vector<uint8_t> chunk;

  if (!o.input.empty()) {
    // A raw file: chunks of chunk_frames * 24 bytes at rate_hz frames per second.
    const size_t chunk_bytes = o.chunk_frames * protocol::kFrameSize;
    for (size_t pos = 0; pos < file_bytes.size() && !g_stop; pos += chunk_bytes, ++tick) {
      if (period_us > 0) sleep_until_us(start_us + static_cast<int64_t>(static_cast<double>(tick) * period_us));
      const size_t n = std::min(chunk_bytes, file_bytes.size() - pos);
      if (pty.write_all(file_bytes.data() + pos, n) < n) ++dropped_chunks;
    }
  } else {
    replay::FaultInjector faults({o.faults_every, o.seed});
    const double frame_rate_hz = o.rate_hz > 0 ? o.rate_hz : 1000.0;
    uint64_t counter_origin = 0;  // index whose device counter is 0 (a power cycle restarts it)
    const auto frame_at = [&](uint64_t i) {
      protocol::ImuFrame f = replay::generated_frame(serial, i, frame_rate_hz);
      if (counter_origin != 0) f.device_us = replay::generated_frame(serial, i - counter_origin, frame_rate_hz).device_us;
      return f;
    };
    uint64_t index = 0;
    while (!g_stop && (o.forever || index < o.generate)) {
      const bool power_cycle = o.power_cycle_after != 0 && index == o.power_cycle_after;
      if (power_cycle) counter_origin = index;  // the unit boots again: its counter starts at 0
      if ((o.unplug_after != 0 && index == o.unplug_after) || power_cycle) {
        // Let the server read what was written, then pull the plug.
        sleep_s(0.3);
        pty.unplug();
        std::fprintf(stderr, "boomsense-replay-bytes: unplugged %s for %.2f s\n", o.link.c_str(), o.unplug_for_s);
        sleep_s(o.unplug_for_s);
        pty.replug();
        std::fprintf(stderr, "boomsense-replay-bytes: replugged %s -> %s\n", o.link.c_str(), pty.slave_path().c_str());
        start_us = now_us(CLOCK_MONOTONIC);
        tick = 0;
      }
      if (period_us > 0) sleep_until_us(start_us + static_cast<int64_t>(static_cast<double>(tick) * period_us));
      chunk.clear();
      const uint64_t first = index;
      for (size_t k = 0; k < o.chunk_frames && (o.forever || index < o.generate); ++k, ++index) {
        uint8_t frame[protocol::kFrameSize];
        protocol::encode_frame(frame_at(index), frame);
        bool corrupt = false;
        const size_t before = chunk.size();
        if (faults.inject(index, frame, chunk, &corrupt) && corrupt && log)
          std::fprintf(log.get(), "# corrupt\t%s\n", hex(chunk.data() + before, protocol::kFrameSize).c_str());
        chunk.insert(chunk.end(), frame, frame + protocol::kFrameSize);
      }
      const int64_t write_us = now_us(CLOCK_REALTIME);
      const size_t written = pty.write_all(chunk.data(), chunk.size());
      if (written < chunk.size()) {
        // Nobody is reading (or we are stopping): the chunk is dropped, as a
        // device drops what its host does not take; not logged as written.
        ++dropped_chunks;
        ++tick;
        continue;
      }
      if (log) {
        for (uint64_t i = first; i < index; ++i) {
          const auto f = frame_at(i);
          uint8_t frame[protocol::kFrameSize];
          protocol::encode_frame(f, frame);
          std::fprintf(log.get(), "%llu\t%u\t%u\t%lld\t%s\n", static_cast<unsigned long long>(i), f.serial, f.device_us,
                       static_cast<long long>(write_us), hex(frame, protocol::kFrameSize).c_str());
        }
      }
      ++tick;
    }
  }
  if (log) std::fflush(log.get());
  if (dropped_chunks)
    std::fprintf(stderr, "boomsense-replay-bytes: %llu writes dropped (the pty was not read)\n",
                 static_cast<unsigned long long>(dropped_chunks));
  // Keep the master open a while so the reader drains the pty before the
  // hangup (closing the master discards unread bytes).
  if (o.linger_s > 0) sleep_s(o.linger_s);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "boomsense-replay-bytes: play a raw byte file or a generated IMU frame stream into a pseudo-terminal.\n"
      "Example: boomsense-replay-bytes --link /tmp/imu1 --generate 5000 --rate-hz 1000 --faults-every 50\n"
      "then:    boomsense-server 127.0.0.1 50000 /tmp/imu1 115200"};
  Options o;
  app.add_option("--link", o.link, "symlink to create for the pty slave (what the server opens)")->required();
  app.add_option("--input", o.input, "raw byte file to play (e.g. a capture of a real serial line)");
  app.add_option("--generate", o.generate, "generate this many frames");
  app.add_flag("--forever", o.forever, "generate frames until SIGINT/SIGTERM");
  app.add_option("--serial", o.serial_text, "serial number of generated frames (24 bits)")->capture_default_str();
  app.add_option("--rate-hz", o.rate_hz, "frames per second (0: as fast as possible)")->capture_default_str();
  app.add_option("--chunk-frames", o.chunk_frames, "frames per write")->capture_default_str();
  app.add_option("--faults-every", o.faults_every, "insert a corrupted frame or garbage every N frames (0: none)");
  app.add_option("--seed", o.seed, "seed of the fault generator")->capture_default_str();
  app.add_option("--unplug-after", o.unplug_after, "unplug after N frames (close the pty, remove the link)");
  app.add_option("--unplug-for-s", o.unplug_for_s, "how long to stay unplugged")->capture_default_str();
  app.add_option("--power-cycle-after", o.power_cycle_after,
                 "power-cycle the unit after N frames: unplugged for --unplug-for-s, then its device counter "
                 "(usec) starts again at 0");
  app.add_option("--start-delay-s", o.start_delay_s, "wait before the first write")->capture_default_str();
  app.add_option("--linger-s", o.linger_s, "keep the pty open after the last write")->capture_default_str();
  app.add_option("--log", o.log, "write one line per valid frame (index, serial, usec, write time, hex); new file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "boomsense-replay-bytes: error: %s\n", e.what());
    return 1;
  }
}
