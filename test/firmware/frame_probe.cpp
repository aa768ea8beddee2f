// frame_probe: counts valid frames in a file or arriving on a tty/pty
// (--file PATH, --tty PATH) or as
// server datagrams on a UDP port (--udp PORT) for --seconds S, and prints one
// summary line "frames N rate_hz R span_s S serials A[,B] bad_datagrams K
// text_lines L lost K period_us P" that the integration test scripts check.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "boomsense/protocol/datagram.hpp"
#include "boomsense/protocol/frame_decoder.hpp"

namespace {

struct Summary {
  uint64_t frames = 0;
  uint64_t bad = 0;
  uint64_t text_lines = 0;
  std::set<uint32_t> serials;
  bool have_first = false;
  uint32_t first_us = 0;
  uint64_t span_us = 0;  // unwrapped device-time span
  uint32_t last_us = 0;
  std::vector<uint32_t> dts_us;  // device-time gaps between consecutive frames

  void add(const boomsense::protocol::ImuFrame& f) {
    ++frames;
    serials.insert(f.serial);
    if (!have_first) {
      have_first = true;
      first_us = last_us = f.device_us;
      return;
    }
    const uint32_t dt_us = f.device_us - last_us;
    span_us += dt_us;
    dts_us.push_back(dt_us);
    last_us = f.device_us;
  }
};

int usage() {
  std::fprintf(stderr, "usage: frame_probe (--tty PATH | --file PATH | --udp PORT) --seconds S\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string tty;
  int udp_port = 0;
  double seconds = 2.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--tty" || key == "--file")
      tty = argv[i + 1];
    else if (key == "--udp")
      udp_port = std::atoi(argv[i + 1]);
    else if (key == "--seconds")
      seconds = std::atof(argv[i + 1]);
    else
      return usage();
  }
  if (tty.empty() == (udp_port == 0)) return usage();

  int fd = -1;
  if (!tty.empty()) {
    fd = ::open(tty.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK);
    if (fd < 0) {
      std::fprintf(stderr, "frame_probe: error: open %s: %s\n", tty.c_str(), std::strerror(errno));
      return 1;
    }
    termios tio{};
    if (tcgetattr(fd, &tio) == 0) {
      cfmakeraw(&tio);
      tcsetattr(fd, TCSANOW, &tio);
    }
  } else {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(udp_port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      std::fprintf(stderr, "frame_probe: error: bind udp %d: %s\n", udp_port, std::strerror(errno));
      return 1;
    }
  }

  Summary summary;
  boomsense::protocol::FrameDecoder decoder;
  std::vector<uint8_t> buf(65536);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n == 0 && !tty.empty()) break;  // end of a file (a pty never gives 0)
    if (n <= 0) continue;
    const size_t size = static_cast<size_t>(n);
    if (!tty.empty()) {
      for (size_t i = 0; i < size; ++i)
        if (buf[i] == '\n') ++summary.text_lines;  // approximate
      decoder.feed(buf.data(), size, [&](const boomsense::protocol::ImuFrame& f, size_t) { summary.add(f); });
      continue;
    }
    boomsense::protocol::DatagramHeader header;
    if (boomsense::protocol::parse_datagram_header(buf.data(), size, header) !=
        boomsense::protocol::DatagramError::kOk) {
      ++summary.bad;
      continue;
    }
    for (size_t r = 0; r < header.record_count; ++r) {
      const auto record = boomsense::protocol::datagram_record(buf.data(), r);
      boomsense::protocol::ImuFrame f;
      if (boomsense::protocol::decode_frame(record.frame_bytes, f) == boomsense::protocol::FrameError::kOk) {
        summary.add(f);
      } else {
        ++summary.bad;
      }
    }
  }
  const double span_s = static_cast<double>(summary.span_us) * 1e-6;
  const double rate_hz = span_s > 0 ? static_cast<double>(summary.frames - 1) / span_s : 0.0;
  std::string serials;
  for (uint32_t s : summary.serials) serials += (serials.empty() ? "" : ",") + std::to_string(s);
  // Frames lost on the way show as gaps of about k periods; counting them
  // gives the sample period independent of losses (a loaded host may drop).
  uint64_t lost = 0;
  for (uint32_t dt_us : summary.dts_us) lost += dt_us > 1500 ? (dt_us + 500) / 1000 - 1 : 0;
  const uint64_t periods = summary.frames > 0 ? summary.frames - 1 + lost : 0;
  const double period_us = periods > 0 ? static_cast<double>(summary.span_us) / static_cast<double>(periods) : 0.0;
  std::printf("frames %llu rate_hz %.1f span_s %.3f serials %s bad %llu text_lines %llu lost %llu period_us %.1f\n",
              static_cast<unsigned long long>(summary.frames), rate_hz, span_s, serials.empty() ? "-" : serials.c_str(),
              static_cast<unsigned long long>(summary.bad), static_cast<unsigned long long>(summary.text_lines),
              static_cast<unsigned long long>(lost), period_us);
  return 0;
}
