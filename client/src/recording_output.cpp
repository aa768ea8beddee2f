#include "boomsense/client/recording_output.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "boomsense/daemon/log.hpp"

namespace boomsense::client {

RecordingOutput::RecordingOutput(int fd, std::string name, int64_t flush_interval_us)
    : fd_(fd), name_(std::move(name)), flush_interval_us_(flush_interval_us) {}

RecordingOutput::RecordingOutput(RecordingOutput&& other) noexcept
    : fd_(other.fd_),
      name_(std::move(other.name_)),
      flush_interval_us_(other.flush_interval_us_),
      last_flush_us_(other.last_flush_us_),
      buffer_(std::move(other.buffer_)),
      rows_(other.rows_),
      failed_(other.failed_) {
  other.fd_ = -1;
}

RecordingOutput::~RecordingOutput() {
  flush();
  if (fd_ > STDERR_FILENO) ::close(fd_);
}

RecordingOutput RecordingOutput::create_file(const std::string& name, std::time_t now, int64_t flush_interval_us) {
  int fd = -1;
  const auto path = protocol::create_new_file(protocol::timestamped_name(name, now), ".tsv", fd);
  return RecordingOutput(fd, path.string(), flush_interval_us);
}

void RecordingOutput::append(const protocol::RecordingRow& row) {
  buffer_ += protocol::format_recording_row(row);
  ++rows_;
}

void RecordingOutput::append_line(std::string_view line) {
  buffer_ += line;
  buffer_ += '\n';
}

void RecordingOutput::flush_if_due(int64_t now_mono_us) {
  if (now_mono_us - last_flush_us_ < flush_interval_us_) return;
  last_flush_us_ = now_mono_us;
  flush();
}

bool RecordingOutput::flush() {
  if (fd_ < 0) return false;
  size_t done = 0;
  while (done < buffer_.size() && !failed_) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      daemon::log(daemon::LogLevel::kError, "{}: write failed: {}", name_, std::strerror(errno));
      failed_ = true;
      break;
    }
    done += static_cast<size_t>(n);
  }
  buffer_.clear();
  return !failed_;
}

}  // namespace boomsense::client
