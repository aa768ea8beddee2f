#include "offline.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "boomsense/protocol/recording.hpp"

namespace boomsense::tool {

OfflineInputs load_offline_inputs(const std::filesystem::path& crane_toml, const std::filesystem::path& calib_dir) {
  return pipeline::load_pipeline_inputs(crane_toml, calib_dir);
}

can::ReferenceLog load_reference_or_throw(const std::filesystem::path& path) {
  can::ReferenceLog log = can::load_reference_log(path);
  if (log.series.empty())
    throw std::runtime_error(path.string() + ": no reference message (identifier 0x0CFF1080) in " +
                             std::to_string(log.stats.frames) + " CAN frames" +
                             (log.lines_bad ? "; first bad line: " + log.first_bad_line : std::string()));
  return log;
}

RunSummary run_recording(pipeline::Pipeline& pipe, const std::filesystem::path& recording,
                         const crane::JointReferenceSeries* reference) {
  RunSummary sum;
  protocol::RecordingReader reader(recording);
  const bool progress = ::isatty(STDERR_FILENO) == 1;
  const auto total_bytes = std::filesystem::file_size(recording);
  size_t ref_i = 0;
  int last_pct = -1;
  while (auto row = reader.next()) {
    const double recv_s = static_cast<double>(row->recv_time_us) * 1e-6;
    if (sum.rows == 0) sum.first_recv_s = recv_s;
    sum.last_recv_s = std::max(sum.last_recv_s, recv_s);
    if (reference) {
      const auto& samples = reference->samples();
      while (ref_i < samples.size() && samples[ref_i].t_s <= recv_s) pipe.push_reference(samples[ref_i++]);
    }
    pipe.push(*row);
    ++sum.rows;
    if (progress && (sum.rows & 0xFFFF) == 0) {
      // Line count is unknown up front: estimate progress from the row width.
      const double pct = 100.0 * static_cast<double>(sum.rows) * 80.0 / static_cast<double>(total_bytes);
      const int p = std::min(99, static_cast<int>(pct));
      if (p != last_pct) {
        std::fprintf(stderr, "\r%s: %3d%% (%llu frames)", recording.filename().c_str(), p,
                     static_cast<unsigned long long>(sum.rows));
        last_pct = p;
      }
    }
  }
  pipe.finish();
  if (progress) std::fprintf(stderr, "\r%s: done (%llu frames)\n", recording.filename().c_str(),
                             static_cast<unsigned long long>(sum.rows));
  if (sum.rows == 0) throw std::runtime_error(recording.string() + ": no frames");
  return sum;
}

void require_angle_units(const pipeline::Pipeline& pipe, const OfflineInputs& in, const std::filesystem::path& recording) {
  for (int unit = 3; unit <= 5; ++unit) {
    if (pipe.unit(unit).frames > 0) continue;
    const auto it = in.crane.serial_by_unit.find(unit);
    throw std::runtime_error(recording.string() + ": no frames from unit " + std::to_string(unit) +
                             (it == in.crane.serial_by_unit.end() ? " (not in [units])"
                                                                  : " (serial " + std::to_string(it->second) + ")") +
                             ", which the joint angles need");
  }
}

std::FILE* open_output(const std::filesystem::path& path, const std::vector<std::filesystem::path>& inputs) {
  std::error_code ec;
  for (const auto& in : inputs)
    if (std::filesystem::exists(path, ec) && std::filesystem::equivalent(path, in, ec))
      throw std::runtime_error(path.string() + ": is an input; refusing to overwrite it");
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(path.string() + ": cannot create: " + std::strerror(errno));
  return f;
}

}  // namespace boomsense::tool
