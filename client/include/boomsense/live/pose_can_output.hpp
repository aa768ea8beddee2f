// The live estimate on the crane's CAN bus (issue 15, docs/can-output.md):
// the J1939 pose message of can/pose_output.hpp at a fixed rate, to a sink:
// a candump -l text stream (a file or FIFO, for logs and tests) or a
// SocketCAN interface (where the kernel has CAN; this machine's has not).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "boomsense/can/frame.hpp"
#include "boomsense/can/pose_output.hpp"
#include "boomsense/live/live_estimator.hpp"

namespace boomsense::can {
class SocketCanSource;
}

namespace boomsense::live {

class CanFrameSink {
 public:
  virtual ~CanFrameSink() = default;
  // False when the frame could not be sent (counted by the caller).
  virtual bool send(const can::CanFrame& frame) = 0;
  // A frame from the bus, if the sink can hear it (address claims).
  virtual std::optional<can::CanFrame> receive() { return std::nullopt; }
  virtual std::string describe() const = 0;
};

// candump -l lines `(sec.usec) IFACE ID#DATA`, one write per line. The file
// is created new (an existing regular file is refused: never overwritten);
// an existing FIFO or character device is opened for writing as it is.
class CandumpStreamSink final : public CanFrameSink {
 public:
  // Throws std::runtime_error "PATH: reason".
  CandumpStreamSink(const std::filesystem::path& path, std::string interface_name);
  ~CandumpStreamSink() override;
  bool send(const can::CanFrame& frame) override;
  std::string describe() const override;

 private:
  std::filesystem::path path_;
  std::string interface_;
  int fd_ = -1;
};

// CAN_RAW on a named interface; hears Address Claimed messages only.
class SocketCanSink final : public CanFrameSink {
 public:
  explicit SocketCanSink(const std::string& interface_name);  // throws where the kernel has no CAN
  ~SocketCanSink() override;
  bool send(const can::CanFrame& frame) override;
  std::optional<can::CanFrame> receive() override;
  std::string describe() const override;

 private:
  std::unique_ptr<can::SocketCanSource> socket_;
};

struct PoseCanStats {
  uint64_t sent = 0;
  uint64_t send_errors = 0;
  uint64_t skipped_no_estimate = 0;  // periods without a fresh estimate (nothing sent)
  bool silenced = false;             // another node won our address
};

class PoseCanOutput {
 public:
  // rate_hz: pose messages per second. max_age_s: an estimate older than
  // this (units silent) is not sent: a controller sees the message stop
  // rather than a frozen pose.
  PoseCanOutput(can::PoseOutputConfig config, double rate_hz, std::unique_ptr<CanFrameSink> sink,
                double max_age_s = 0.2);

  // Between loop turns: sends the claim first, then a pose message when one
  // is due. now_us: the cabin clock (CLOCK_REALTIME, the frames' stamps).
  void tick(int64_t now_us, const AngleView& estimate);
  const PoseCanStats& stats() const { return stats_; }
  std::string describe() const { return sink_->describe(); }

 private:
  can::PoseOutputConfig config_;
  int64_t period_us_;
  int64_t max_age_us_;
  std::unique_ptr<CanFrameSink> sink_;
  can::AddressClaim claim_;
  bool claimed_ = false;
  int64_t next_us_ = 0;
  PoseCanStats stats_;
};

}  // namespace boomsense::live
