#include "boomsense/live/pose_can_output.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/can/candump.hpp"
#include "boomsense/can/j1939.hpp"
#include "boomsense/can/socketcan.hpp"
#include "boomsense/can/standard_output.hpp"
#include "boomsense/daemon/log.hpp"
#include "boomsense/daemon/output.hpp"
#include "boomsense/protocol/recording.hpp"

namespace boomsense::live {

namespace {
constexpr int64_t kReopen_us = 200'000;  // a FIFO without a reader is tried again this often
}  // namespace

CandumpStreamSink::CandumpStreamSink(const std::filesystem::path& path, std::string interface_name)
    : path_(path), interface_(std::move(interface_name)) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode))) {
    fifo_ = S_ISFIFO(st.st_mode);
    // O_NONBLOCK: a FIFO without a reader is ENXIO at once instead of an
    // open() that waits for one (before READY, silently); writes never wait.
    fd_ = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
      const int err = errno;
      if (!(fifo_ && err == ENXIO)) throw std::runtime_error(path.string() + ": cannot open: " + std::strerror(err));
      problem_ = "no reader on the FIFO";
    }
    return;
  }
  if (S_ISDIR(st.st_mode)) throw std::runtime_error(path.string() + ": is a directory");
  // A new file, as every output of the project: PATH, else PATH-1, PATH-2, ...
  // (a unit restarted by systemd writes the next name, never over the last).
  const std::string ext = path.extension().string();
  std::string base = path.string();
  base.resize(base.size() - ext.size());
  path_ = protocol::create_new_file(base, ext, fd_);
  created_ = true;
}

CandumpStreamSink::~CandumpStreamSink() {
  if (fd_ >= 0) ::close(fd_);
}

void CandumpStreamSink::abandon() {
  if (!created_ || bytes_ > 0) return;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(path_.c_str());
  created_ = false;
}

bool CandumpStreamSink::reopen(int64_t now_us) {
  if (now_us < next_open_us_) return false;
  next_open_us_ = now_us + kReopen_us;
  fd_ = ::open(path_.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    problem_ = errno == ENXIO ? "no reader on the FIFO" : fmt::format("cannot open: {}", std::strerror(errno));
    return false;
  }
  new_reader_ = true;
  return true;
}

void CandumpStreamSink::service(int64_t now_us) {
  if (!fifo_) return;
  if (fd_ >= 0) {
    // The write end of a FIFO whose reader closed it polls as an error.
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, 0) > 0 && (p.revents & POLLERR) != 0) {
      ::close(fd_);
      fd_ = -1;
      next_open_us_ = now_us + kReopen_us;
      problem_ = "its reader closed the FIFO";
    }
    return;
  }
  reopen(now_us);
}

bool CandumpStreamSink::take_new_reader() {
  const bool r = new_reader_;
  new_reader_ = false;
  return r;
}

SendResult CandumpStreamSink::send(const can::CanFrame& frame) {
  if (fd_ < 0 && !(fifo_ && reopen(frame.t_us))) return fifo_ ? SendResult::kDropped : SendResult::kFailed;
  std::string line = can::format_candump_line(frame, interface_);
  line += '\n';
  // One write per line, never waiting (a line is far below PIPE_BUF: a pipe
  // takes it whole or not at all), so a reader never sees half a frame.
  const daemon::WriteResult r = daemon::write_without_blocking(fd_, line);
  if (r == daemon::WriteResult::kWritten) {
    bytes_ += line.size();
    return SendResult::kSent;
  }
  if (r == daemon::WriteResult::kNoRoom) {
    problem_ = fifo_ ? "the FIFO is full: its reader is not reading" : "the device takes nothing";
    return SendResult::kDropped;
  }
  const int err = errno;
  if (fifo_ && err == EPIPE) {  // the reader closed it: wait for the next one
    ::close(fd_);
    fd_ = -1;
    next_open_us_ = frame.t_us + kReopen_us;
    problem_ = "its reader closed the FIFO";
    return SendResult::kDropped;
  }
  problem_ =
      err == 0 ? std::string("write failed: a short write") : fmt::format("write failed: {}", std::strerror(err));
  return SendResult::kFailed;
}

std::string CandumpStreamSink::describe() const {
  return fmt::format("candump stream {}{}", path_.string(), fifo_ ? " (FIFO)" : "");
}

SocketCanSink::SocketCanSink(const std::string& interface_name)
    : socket_(std::make_unique<can::SocketCanSource>(
          interface_name,
          // Receive only Address Claimed and Request frames (PF 0xEE, 0xEA; any source, to anyone).
          std::vector<can::CanFilter>{can::CanFilter{can::kPgnAddressClaimed << 8, 0x03FF0000u, true},
                                      can::CanFilter{can::kPgnRequest << 8, 0x03FF0000u, true}})) {}

SocketCanSink::~SocketCanSink() = default;

SendResult SocketCanSink::send(const can::CanFrame& frame) {
  if (socket_->write(frame)) return SendResult::kSent;
  const int err = socket_->last_errno();
  problem_ = std::strerror(err);
  // A full transmit queue (no node acknowledging, bus off): the frame waits
  // nowhere; the next period sends a fresh pose.
  return (err == EAGAIN || err == EWOULDBLOCK || err == ENOBUFS) ? SendResult::kDropped : SendResult::kFailed;
}

std::optional<can::CanFrame> SocketCanSink::receive() {
  can::CanFrame f;
  try {
    if (socket_->read(f, 0) == can::CanReadStatus::kFrame) return f;
  } catch (const std::exception& e) {  // the interface went down: the output goes on trying
    if (!said_read_error_)
      daemon::log(daemon::LogLevel::kWarning, "CAN output: {} (address claims not heard)", e.what());
    said_read_error_ = true;
  }
  return std::nullopt;
}

std::string SocketCanSink::describe() const { return socket_->describe(); }

PoseCanOutput::PoseCanOutput(can::PoseOutputConfig config, double rate_hz, std::unique_ptr<CanFrameSink> sink,
                             double max_age_s, SensorReader sensors)
    : config_(std::move(config)),
      max_age_us_(static_cast<int64_t>(max_age_s * 1e6)),
      sink_(std::move(sink)),
      sensors_(std::move(sensors)),
      schedule_(static_cast<int64_t>(std::llround(1e6 / rate_hz))) {
  if (config_.proprietary)
    claims_.push_back(Claim{config_.layout.source, config_.name, can::AddressClaim(config_.layout.source, config_.name),
                            true, false, {config_.layout.pgn}});
  first_sensor_ = claims_.size();
  for (const auto& s : config_.sensors)
    claims_.push_back(Claim{s.source, s.name, can::AddressClaim(s.source, s.name), true, false,
                            {can::kPgnSlopeSensor2, can::kPgnAngularRate, can::kPgnAcceleration}});
}

void PoseCanOutput::count(SendResult r) {
  if (r == SendResult::kSent) return;
  if (r == SendResult::kDropped) {
    ++stats_.dropped;
    if (!said_dropped_)
      daemon::log(daemon::LogLevel::kWarning,
                  "CAN output: {}: {}: pose messages are dropped (and counted) until it takes them again; the "
                  "recording goes on",
                  sink_->describe(), sink_->problem());
    said_dropped_ = true;
    return;
  }
  ++stats_.send_errors;
  if (!said_failed_)
    daemon::log(daemon::LogLevel::kError, "CAN output: {}: {}: pose messages are not sent (counted); the recording "
                "goes on", sink_->describe(), sink_->problem());
  said_failed_ = true;
}

// What the bus says to us: claims of our addresses (J1939-81) and Requests
// (J1939-21): for Address Claimed, every address asked claims again at once
// (a node that asks must hear us without waiting for our next claim); for a
// PGN an address asked does not send, a NACK.
void PoseCanOutput::hear(int64_t now_us) {
  for (auto f = sink_->receive(); f; f = sink_->receive()) {
    for (size_t i = 0; i < claims_.size(); ++i) {
      Claim& c = claims_[i];
      const auto verdict = c.watch.push(*f);
      if (verdict == can::AddressClaim::Verdict::kWeWin && !c.silenced) {
        c.pending = true;  // defend the address: claim again now
      } else if (verdict == can::AddressClaim::Verdict::kWeLose && !c.silenced) {
        c.silenced = true;
        if (i < first_sensor_) {
          stats_.silenced = true;
          daemon::log(daemon::LogLevel::kError,
                      "CAN output: another node claimed source address 0x{:02X} with a higher-priority NAME: the pose "
                      "is no longer sent (set can.output.source_address)",
                      c.source);
        } else {
          ++stats_.sensors_silenced;
          daemon::log(daemon::LogLevel::kError,
                      "CAN output: another node claimed source address 0x{:02X} with a higher-priority NAME: the slope "
                      "sensor of unit {} is no longer sent (set its can.output.sensor source_address)",
                      c.source, config_.sensors[i - first_sensor_].unit);
        }
      }
    }
    const auto request = can::decode_request(*f);
    if (!request) continue;
    std::vector<uint8_t> ours;
    for (const Claim& c : claims_)
      if (!c.silenced) ours.push_back(c.source);
    for (const uint8_t source : can::addressed(*request, ours)) {
      for (Claim& c : claims_) {
        if (c.source != source) continue;
        if (request->pgn == can::kPgnAddressClaimed) {
          const SendResult r = sink_->send(can::address_claim_frame(c.source, c.name, now_us));
          if (r == SendResult::kSent) {
            ++stats_.requests_answered;
          } else {
            c.pending = true;  // sent with the next period's claims
            count(r);
          }
        } else if (request->destination != can::kGlobalAddress &&
                   std::find(c.pgns.begin(), c.pgns.end(), request->pgn) == c.pgns.end()) {
          // J1939-21: a request to us for what we do not have is answered with a NACK.
          if (sink_->send(can::nack_frame(c.source, request->requester, request->pgn, now_us)) == SendResult::kSent)
            ++stats_.nacks;
        }
      }
    }
  }
}

bool PoseCanOutput::send_claims(int64_t now_us) {
  if (sink_->take_new_reader())
    for (Claim& c : claims_) c.pending = true;
  bool all = true;
  for (Claim& c : claims_) {
    if (!c.pending || c.silenced) continue;
    const SendResult r = sink_->send(can::address_claim_frame(c.source, c.name, now_us));
    if (r != SendResult::kSent) {
      count(r);
      all = false;
      break;
    }
    c.pending = false;
  }
  (void)sink_->take_new_reader();  // a reader this very send found has the claims
  return all;
}

void PoseCanOutput::tick(int64_t now_us, const PoseEstimate& estimate) {
  sink_->service(now_us);
  hear(now_us);
  bool any_voice = false;
  for (const Claim& c : claims_) any_voice = any_voice || !c.silenced;
  if (!any_voice) return;
  if (!schedule_.take(now_us)) return;
  // The claims go before the first message, and again before the messages
  // to each new reader of a FIFO; a claim the sink could not take is tried
  // again the next period (no message before it).
  if (!send_claims(now_us)) return;
  if (config_.proprietary && !claims_[0].silenced) {
    const auto t_us = static_cast<int64_t>(std::llround(estimate.t_s * 1e6));
    if (!estimate.valid || now_us - t_us > max_age_us_) {
      ++stats_.skipped_no_estimate;
    } else {
      const SendResult r = sink_->send(can::encode_pose_frame(config_.layout, estimate.q, now_us));
      if (r == SendResult::kSent) ++stats_.sent;
      count(r);
      if (r != SendResult::kSent) return;
    }
  }
  if (config_.sensors.empty() || !sensors_) return;
  const std::vector<SensorReadings> readings = sensors_(static_cast<double>(now_us) * 1e-6);
  for (size_t i = 0; i < config_.sensors.size() && i < readings.size(); ++i) {
    const Claim& c = claims_[first_sensor_ + i];
    const SensorReadings& r = readings[i];
    // A unit that fell silent: its sensor stops (no frozen values).
    if (c.silenced || !r.unit_fresh) continue;
    const uint8_t prio = config_.sensors[i].priority;
    for (const can::CanFrame& f :
         {can::standard_frame(can::kPgnSlopeSensor2, prio, c.source, can::encode_ssi2(r.slope), now_us),
          can::standard_frame(can::kPgnAngularRate, prio, c.source, can::encode_ari(r.rate), now_us),
          can::standard_frame(can::kPgnAcceleration, prio, c.source, can::encode_accs(r.accel), now_us)}) {
      const SendResult res = sink_->send(f);
      if (res != SendResult::kSent) {
        count(res);
        return;
      }
      ++stats_.standard_sent;
    }
  }
}

}  // namespace boomsense::live
