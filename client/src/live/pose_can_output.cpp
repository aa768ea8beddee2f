#include "boomsense/live/pose_can_output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/can/candump.hpp"
#include "boomsense/can/socketcan.hpp"
#include "boomsense/daemon/log.hpp"

namespace boomsense::live {

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}

CandumpStreamSink::CandumpStreamSink(const std::filesystem::path& path, std::string interface_name)
    : path_(path), interface_(std::move(interface_name)) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISFIFO(st.st_mode) && !S_ISCHR(st.st_mode))
      throw std::runtime_error(path.string() + ": exists (the CAN output is never written over a file)");
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  } else {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  }
  if (fd_ < 0) throw std::runtime_error(path.string() + ": " + std::strerror(errno));
}

CandumpStreamSink::~CandumpStreamSink() {
  if (fd_ >= 0) ::close(fd_);
}

bool CandumpStreamSink::send(const can::CanFrame& frame) {
  std::string line = can::format_candump_line(frame, interface_);
  line += '\n';
  // One write per line: a reader following the file never sees half a frame.
  const ssize_t n = ::write(fd_, line.data(), line.size());
  return n == static_cast<ssize_t>(line.size());
}

std::string CandumpStreamSink::describe() const { return "candump stream " + path_.string(); }

SocketCanSink::SocketCanSink(const std::string& interface_name)
    : socket_(std::make_unique<can::SocketCanSource>(
          interface_name,
          // Receive only Address Claimed frames (PF 0xEE, any source, to anyone).
          std::vector<can::CanFilter>{can::CanFilter{can::kPgnAddressClaimed << 8, 0x03FF0000u, true}})) {}

SocketCanSink::~SocketCanSink() = default;

bool SocketCanSink::send(const can::CanFrame& frame) { return socket_->write(frame); }

std::optional<can::CanFrame> SocketCanSink::receive() {
  can::CanFrame f;
  if (socket_->read(f, 0) == can::CanReadStatus::kFrame) return f;
  return std::nullopt;
}

std::string SocketCanSink::describe() const { return socket_->describe(); }

PoseCanOutput::PoseCanOutput(can::PoseOutputConfig config, double rate_hz, std::unique_ptr<CanFrameSink> sink,
                             double max_age_s)
    : config_(config),
      period_us_(static_cast<int64_t>(std::llround(1e6 / rate_hz))),
      max_age_us_(static_cast<int64_t>(max_age_s * 1e6)),
      sink_(std::move(sink)),
      claim_(config.layout.source, config.name) {}

void PoseCanOutput::tick(int64_t now_us, const AngleView& estimate) {
  for (auto f = sink_->receive(); f; f = sink_->receive()) {
    const auto verdict = claim_.push(*f);
    if (verdict == can::AddressClaim::Verdict::kWeWin) {
      claimed_ = false;  // defend the address: claim again now
    } else if (verdict == can::AddressClaim::Verdict::kWeLose && !stats_.silenced) {
      stats_.silenced = true;
      daemon::log(daemon::LogLevel::kError,
                  "CAN output: another node claimed source address 0x{:02X} with a higher-priority NAME: the pose is "
                  "no longer sent (set can.output.source_address)",
                  config_.layout.source);
    }
  }
  if (stats_.silenced) return;
  if (!claimed_) {
    claimed_ = sink_->send(can::address_claim_frame(config_.layout.source, config_.name, now_us));
    if (!claimed_) ++stats_.send_errors;
    if (next_us_ == 0) next_us_ = now_us;
  }
  if (now_us < next_us_) return;
  // The schedule keeps its phase; after a stall it restarts from now
  // instead of sending a burst.
  next_us_ += period_us_;
  if (next_us_ <= now_us) next_us_ = now_us + period_us_;
  const auto t_us = static_cast<int64_t>(std::llround(estimate.t_s * 1e6));
  if (!estimate.valid || now_us - t_us > max_age_us_) {
    ++stats_.skipped_no_estimate;
    return;
  }
  crane::JointState q;
  q.q1_rad = estimate.q1_deg * kDeg;
  q.q2_rad = estimate.q2_deg * kDeg;
  q.q3_rad = estimate.q3_deg * kDeg;
  q.q4_m = estimate.q4_m;
  if (sink_->send(can::encode_pose_frame(config_.layout, q, now_us)))
    ++stats_.sent;
  else
    ++stats_.send_errors;
}

}  // namespace boomsense::live
