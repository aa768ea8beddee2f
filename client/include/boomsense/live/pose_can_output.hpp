// The live estimate on the crane's CAN bus (issue 15, docs/can-output.md):
// the J1939 pose message of can/pose_output.hpp at a fixed rate, to a sink:
// a candump -l text stream (a file or FIFO, for logs and tests) or a
// SocketCAN interface (where the kernel has CAN; this machine's has not).
//
// No sink ever waits (issue 24): a FIFO whose reader stops reading, a FIFO
// with no reader yet, a CAN bus whose transmit queue is full, each drops the
// frame it cannot take now, and PoseCanOutput counts it and says once that
// the pose is being dropped; the client's loop (recording, status line,
// --duration-s) never waits for a reader.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/can/frame.hpp"
#include "boomsense/can/pose_output.hpp"
#include "boomsense/live/estimate.hpp"
#include "boomsense/live/rate_schedule.hpp"
#include "boomsense/live/segment_sensors.hpp"

namespace boomsense::can {
class SocketCanSource;
}

namespace boomsense::live {

enum class SendResult : uint8_t {
  kSent,
  kDropped,  // the sink cannot take it now (no reader, a full pipe or queue): lost, the sink is fine
  kFailed,   // a write error (a full disk, a file size limit, a bus error)
};

class CanFrameSink {
 public:
  virtual ~CanFrameSink() = default;
  // Never waits. Why a frame was not sent: problem().
  virtual SendResult send(const can::CanFrame& frame) = 0;
  // A frame from the bus, if the sink can hear it (address claims).
  virtual std::optional<can::CanFrame> receive() { return std::nullopt; }
  virtual std::string describe() const = 0;
  // Why the last send() was not kSent, in a few words ("no reader", a
  // system error's text).
  virtual std::string problem() const { return {}; }
  // Every loop turn, without waiting: a FIFO notices a reader that left
  // and looks for the next one (every 0.2 s), even while nothing is sent.
  virtual void service(int64_t /*now_us*/) {}
  // True once after a new reader attached (a FIFO reopened): the address
  // claim is sent again, first, for it.
  virtual bool take_new_reader() { return false; }
  // A start that fails leaves nothing behind: removes the file this sink
  // created if nothing was written to it.
  virtual void abandon() {}
};

// candump -l lines `(sec.usec) IFACE ID#DATA`, one write per line, never
// waiting. A path that does not exist, or an existing regular file, gives a
// new file (INTERFACES section 2's rule: PATH, else PATH-1, PATH-2, ...
// before the extension; never written over). An existing FIFO or character
// device is written in place, non-blocking: a FIFO without a reader (at
// start, or after its reader closed it) drops the pose and is reopened
// every 0.2 s; a full pipe (a reader that stopped reading) drops it too.
class CandumpStreamSink final : public CanFrameSink {
 public:
  // Throws std::runtime_error "PATH: reason".
  CandumpStreamSink(const std::filesystem::path& path, std::string interface_name);
  ~CandumpStreamSink() override;
  CandumpStreamSink(const CandumpStreamSink&) = delete;
  CandumpStreamSink& operator=(const CandumpStreamSink&) = delete;
  SendResult send(const can::CanFrame& frame) override;
  void service(int64_t now_us) override;
  std::string describe() const override;
  std::string problem() const override { return problem_; }
  bool take_new_reader() override;
  void abandon() override;
  const std::filesystem::path& path() const { return path_; }  // the file written (a suffix added if taken)

 private:
  bool reopen(int64_t now_us);

  std::filesystem::path path_;
  std::string interface_;
  int fd_ = -1;
  bool fifo_ = false;
  bool created_ = false;  // a regular file this sink made
  uint64_t bytes_ = 0;
  int64_t next_open_us_ = 0;
  bool new_reader_ = false;
  std::string problem_;
};

// CAN_RAW on a named interface; hears Address Claimed messages only. Sends
// without waiting (a full transmit queue, a bus off: dropped).
class SocketCanSink final : public CanFrameSink {
 public:
  explicit SocketCanSink(const std::string& interface_name);  // throws where the kernel has no CAN
  ~SocketCanSink() override;
  SendResult send(const can::CanFrame& frame) override;
  std::optional<can::CanFrame> receive() override;
  std::string describe() const override;
  std::string problem() const override { return problem_; }

 private:
  std::unique_ptr<can::SocketCanSource> socket_;
  std::string problem_;
  bool said_read_error_ = false;
};

struct PoseCanStats {
  uint64_t sent = 0;                 // proprietary pose messages
  uint64_t standard_sent = 0;        // SSI2, ARI and ACCS frames
  uint64_t dropped = 0;              // the sink could not take them (no reader, full pipe or queue)
  uint64_t send_errors = 0;          // write errors
  uint64_t skipped_no_estimate = 0;  // periods without a fresh estimate (no pose message sent)
  uint64_t requests_answered = 0;    // Requests for Address Claimed answered (one claim per address asked)
  uint64_t nacks = 0;                // Requests for a PGN we do not send, to one of our addresses
  bool silenced = false;             // another node won the pose message's address
  uint64_t sensors_silenced = 0;     // standard sensors whose address another node won
};

// The readings of the standard sensors (in the configuration's order), asked
// once per period; `now_s` the cabin clock.
using SensorReader = std::function<std::vector<SensorReadings>(double now_s)>;

class PoseCanOutput {
 public:
  // rate_hz: messages per second (each of them). max_age_s: an estimate older
  // than this (units silent) is not sent: a controller sees the message stop
  // rather than a frozen pose. `sensors`: reads the standard messages'
  // values when the configuration has sensors (else unused).
  PoseCanOutput(can::PoseOutputConfig config, double rate_hz, std::unique_ptr<CanFrameSink> sink,
                double max_age_s = 0.2, SensorReader sensors = {});

  // Between loop turns: answers what the bus asked (Request for Address
  // Claimed, contested claims), sends the claims first, then the messages
  // when due. now_us: the cabin clock (CLOCK_REALTIME, the frames' stamps).
  // Never waits for the sink; what it drops is counted and said once.
  void tick(int64_t now_us, const PoseEstimate& estimate);
  const PoseCanStats& stats() const { return stats_; }
  std::string describe() const { return sink_->describe(); }
  void abandon() { sink_->abandon(); }

 private:
  struct Claim {
    uint8_t source;
    uint64_t name;
    can::AddressClaim watch;
    bool pending = true;  // to be (re)sent before the next message from it
    bool silenced = false;
    std::vector<uint32_t> pgns;  // what it sends (a Request for another is refused)
  };
  void count(SendResult r);
  void hear(int64_t now_us);
  bool send_claims(int64_t now_us);

  can::PoseOutputConfig config_;
  int64_t max_age_us_;
  std::unique_ptr<CanFrameSink> sink_;
  SensorReader sensors_;
  std::vector<Claim> claims_;  // [0] the proprietary message's when it is sent, then the sensors'
  size_t first_sensor_ = 0;
  RateSchedule schedule_;
  bool said_dropped_ = false;
  bool said_failed_ = false;
  PoseCanStats stats_;
};

}  // namespace boomsense::live
