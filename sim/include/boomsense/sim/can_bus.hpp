// The crane's CAN bus as the cabin computer's adapter logs it: the ECU's
// joint measurements (INTERFACES section 3) and the other devices' traffic.
//
// The ECU measures the actual joints (commanded + hydraulic compliance +
// jolts) with its own errors (crane_instance.hpp EcuErrors): on its own
// 1 kHz input grid (its own crystal) it low-passes each joint
// (y += (1 - e^{-dt/tau}) (q - y)), and every 1/rate_hz it sends
//   value = round((offset + (1 + scale) y(t - delay) + noise) / resolution) * resolution
// encoded as in section 3. The same bus carries (SAE J1939-21/-71/-73):
//   0x18EEFF80 / 0x18EEFF81  address claims of the ECU and another controller at start,
//   0x0CFF1081               PGN 0xFF10 from source address 0x81 (another device), other data,
//   0x0CF00400               engine EEC1 (speed at 0.125 rpm/bit),
//   0x18FEEE00               engine temperature ET1, 1 Hz,
//   0x1CECFF80 + 0x1CEBFF80  the ECU's DM1 as a BAM transport broadcast (TP.CM, then TP.DT
//                            packets 50 ms apart), every dm1_period_s.
// Stamps are the laptop's receive time: send + latency + jitter; the adapter
// drops frames during short receive overruns (dropout_*). Decoders must take
// only 0x0CFF1080.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "boomsense/sim/crane_instance.hpp"
#include "boomsense/sim/params.hpp"
#include "boomsense/sim/rng.hpp"

namespace boomsense::sim {

// The ECU's measurement model, stepped forward in time.
class EcuModel {
 public:
  using JointSource = std::function<std::array<double, 4>(double t_s)>;  // actual q1..q4 at true time
  EcuModel(const CanParams& params, const EcuErrors& errors, JointSource joints, uint64_t seed);
  // The measured q1..q4 the ECU sends at true time t_send (non-decreasing calls).
  std::array<double, 4> measure(double t_send_s);

 private:
  CanParams p_;
  EcuErrors e_;
  JointSource joints_;
  Rng rng_;
  std::array<double, 4> y_{};
  double t_filter_s_ = 0.0;
  bool started_ = false;
};

struct CanFrame {
  double t_s = 0.0;   // true time of the adapter's stamp
  std::string frame;  // "0CFF1080#0100FFFF1027C409" (candump -l without stamp and interface)
};

class CanTraffic {
 public:
  CanTraffic(const CanParams& params, const EcuErrors& errors, EcuModel::JointSource joints, uint64_t seed);
  // The next frame in stamp order (endless).
  CanFrame next();

 private:
  struct Source {
    double next_s = 0.0;
    double period_s = 1.0;
    int kind = 0;
  };
  std::string payload(int kind, double t_s);
  bool dropped(double t_s);

  CanParams p_;
  EcuModel ecu_;
  Rng rng_;
  std::vector<Source> sources_;
  std::vector<CanFrame> pending_;  // frames of one burst (TP.DT), in order
  double last_stamp_s_ = -1e300;
  double dropout_start_s_ = 0.0, dropout_end_s_ = -1.0;
  uint8_t other_counter_ = 0;
};

// The data field of the ECU frame (section 3): "0CFF1080#" + 16 hex digits.
std::string ecu_frame_text(double q1_rad, double q2_rad, double q3_rad, double q4_m);

}  // namespace boomsense::sim
