// Decoder throughput on one core, beside memcpy bandwidth of the same buffer
// (goal >= 500 MB/s, docs/performance.md). Usage:
//   bench_decoder_throughput [MiB=64] [read_bytes=4096] [repeats=5]
// Streams: clean frames, and frames with a fault every 50 (corrupted frame or
// garbage with 0x0D bytes, as boomsense-replay-bytes --faults-every 50).
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "boomsense/protocol/frame_decoder.hpp"
#include "boomsense/replay/stream.hpp"

namespace bp = boomsense::protocol;

namespace {

std::vector<uint8_t> make_stream(size_t bytes, uint64_t faults_every) {
  std::vector<uint8_t> out;
  out.reserve(bytes + 128);
  boomsense::replay::FaultInjector faults({faults_every, 7});
  for (uint64_t i = 0; out.size() < bytes; ++i) {
    uint8_t f[bp::kFrameSize];
    bp::encode_frame(boomsense::replay::generated_frame(0x123456, i, 1000.0), f);
    bool corrupt = false;
    faults.inject(i, f, out, &corrupt);
    out.insert(out.end(), f, f + bp::kFrameSize);
  }
  out.resize(bytes);
  return out;
}

// Thread CPU time, not wall time: on a shared machine the wall clock also
// counts the time other processes held the core; "MB/s on one core" is
// bytes per second of this thread's own CPU time.
double cpu_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// Best of `repeats` (the least disturbed run on a shared machine).
double decode_mbps(const std::vector<uint8_t>& data, size_t read_bytes, int repeats, uint64_t& frames) {
  double best = 0;
  for (int r = 0; r < repeats; ++r) {
    bp::FrameDecoder decoder;
    uint64_t sum = 0;
    const double t0 = cpu_now_s();
    for (size_t pos = 0; pos < data.size(); pos += read_bytes) {
      const size_t n = std::min(read_bytes, data.size() - pos);
      decoder.feed(data.data() + pos, n, [&](const bp::ImuFrame& f, size_t) { sum += f.device_us; });
    }
    const double s = cpu_now_s() - t0;
    frames = decoder.stats().frames_accepted + (sum == 42 ? 1 : 0);  // keep `sum` alive
    best = std::max(best, static_cast<double>(data.size()) / s / 1e6);
  }
  return best;
}

double memcpy_mbps(const std::vector<uint8_t>& data, size_t chunk, int repeats) {
  std::vector<uint8_t> dst(data.size());
  double best = 0;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = cpu_now_s();
    for (size_t pos = 0; pos < data.size(); pos += chunk) {
      std::memcpy(dst.data() + pos, data.data() + pos, std::min(chunk, data.size() - pos));
    }
    const double s = cpu_now_s() - t0;
    volatile uint8_t sink = dst[static_cast<size_t>(r) % dst.size()];
    (void)sink;
    best = std::max(best, static_cast<double>(data.size()) / s / 1e6);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const size_t mib = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 64;
  const size_t read_bytes = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 4096;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
  const size_t bytes = mib << 20;
  std::printf("buffer %zu MiB, reads of %zu bytes, best of %d, per second of thread CPU time\n", mib, read_bytes,
              repeats);
  const auto clean = make_stream(bytes, 0);
  const auto faulty = make_stream(bytes, 50);
  uint64_t frames_clean = 0, frames_faulty = 0;
  const double copy = memcpy_mbps(clean, read_bytes, repeats);
  const double dec_clean = decode_mbps(clean, read_bytes, repeats, frames_clean);
  const double dec_faulty = decode_mbps(faulty, read_bytes, repeats, frames_faulty);
  std::printf("memcpy                 %8.0f MB/s\n", copy);
  std::printf("decoder, clean stream  %8.0f MB/s  (%.1f M frames/s, %llu frames)\n", dec_clean, dec_clean / 24.0,
              static_cast<unsigned long long>(frames_clean));
  std::printf("decoder, fault every 50 %7.0f MB/s  (%llu frames)\n", dec_faulty,
              static_cast<unsigned long long>(frames_faulty));
  return 0;
}
