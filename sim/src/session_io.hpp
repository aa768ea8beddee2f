// File writing shared by session.cpp and dataset.cpp (private to sim/).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "boomsense/protocol/files.hpp"
#include "boomsense/protocol/recording.hpp"
#include "boomsense/sim/can_bus.hpp"
#include "boomsense/sim/scene.hpp"
#include "boomsense/sim/session.hpp"

namespace boomsense::sim::io {

// Every output of the simulator: created new (an existing name is never
// overwritten), written to a temporary and linked into place by finish(), so
// a failed run leaves no truncated file (protocol::OutputFile).
using File = std::unique_ptr<protocol::OutputFile>;

inline File create_new(const std::filesystem::path& path, std::vector<std::filesystem::path>& files) {
  auto f = std::make_unique<protocol::OutputFile>(path, std::vector<std::filesystem::path>{},
                                                  protocol::OutputFile::Mode::kCreateNew);
  files.push_back(path);
  return f;
}

inline void finish(File& f, const std::filesystem::path& /*path: named by the file itself*/) { f->commit(); }

inline void put(protocol::OutputFile* f, const std::string& s) { f->write(s); }

// Epoch microseconds as "s.uuuuuu" (exact, no floating point).
inline std::string epoch_text(int64_t us) { return fmt::format("{}.{:06d}", us / 1000000, us % 1000000); }

inline void prepare_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw std::runtime_error(dir.string() + ": cannot create output directory");
  }
}

// The recording: header comment lines, the column comment, the rows.
inline uint64_t write_recording(const std::filesystem::path& path, RecordingGenerator& gen, const std::string& header,
                                std::vector<std::filesystem::path>& files) {
  File f = create_new(path, files);
  put(f.get(), header);
  put(f.get(), "# ax\tay\taz\tgx\tgy\tgz\ttemp\tserial\tsend_s\tsend_us\trecv_s\trecv_us\tusec\n");
  protocol::RecordingRow row;
  uint64_t n = 0;
  while (gen.next(row)) {
    put(f.get(), protocol::format_recording_row(row));
    ++n;
  }
  finish(f, path);
  return n;
}
// The CAN log of a session: candump -l lines of every frame stamped before `duration_s`.
inline void write_can_log(const std::filesystem::path& path, Scene& scene, const SimParams& params, uint64_t seed,
                          double duration_s, int64_t epoch_us, std::vector<std::filesystem::path>& files) {
  File f = create_new(path, files);
  CanTraffic bus(
      params.can, scene.instance().ecu,
      [&scene](double t) {
        const auto q = scene.joint_tracks(t);
        return std::array<double, 4>{q.q1_rad, q.q2_rad, q.q3_rad, q.q4_m};
      },
      seed);
  for (CanFrame c = bus.next(); c.t_s < duration_s; c = bus.next()) {
    put(f.get(), fmt::format("({}) can0 {}\n", epoch_text(epoch_us + std::llround(c.t_s * 1e6)), c.frame));
  }
  finish(f, path);
}

}  // namespace boomsense::sim::io
