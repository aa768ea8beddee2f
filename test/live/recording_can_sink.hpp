// The live CAN output's stand-in for an interface in test_egress: it keeps
// every frame sent and, given a bus, hands out what the other nodes put on
// it, oldest first (none without one).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "boomsense/can/frame.hpp"
#include "boomsense/live/pose_can_output.hpp"

namespace boomsense::testing {

class RecordingCanSink final : public live::CanFrameSink {
 public:
  explicit RecordingCanSink(std::vector<can::CanFrame>* sent, std::vector<can::CanFrame>* bus = nullptr)
      : sent_(sent), bus_(bus) {}
  live::SendResult send(const can::CanFrame& f) override {
    sent_->push_back(f);
    return live::SendResult::kSent;
  }
  std::optional<can::CanFrame> receive() override {
    if (!bus_ || bus_->empty()) return std::nullopt;
    can::CanFrame f = bus_->front();
    bus_->erase(bus_->begin());
    return f;
  }
  std::string describe() const override { return "test sink"; }

 private:
  std::vector<can::CanFrame>* sent_;
  std::vector<can::CanFrame>* bus_;
};

}  // namespace boomsense::testing
