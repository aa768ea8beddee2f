#include "boomsense/sim/can_bus.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace boomsense::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kEcuStep_s = 1e-3;  // the ECU's input grid

enum Kind : int { kEcu, kOtherEcu, kEngine, kEngineTemp, kDm1, kClaims };

std::string hex(const std::vector<uint8_t>& bytes) {
  std::string s;
  for (uint8_t b : bytes) s += fmt::format("{:02X}", b);
  return s;
}

}  // namespace

std::string ecu_frame_text(double q1_rad, double q2_rad, double q3_rad, double q4_m) {
  auto i16 = [](double v, double lsb) {
    return static_cast<uint16_t>(static_cast<int16_t>(std::clamp(std::nearbyint(v / lsb), -32768.0, 32767.0)));
  };
  const uint16_t w[4] = {i16(q1_rad, 1e-4), i16(q2_rad, 1e-4), i16(q3_rad, 1e-4),
                         static_cast<uint16_t>(std::clamp(std::nearbyint(q4_m * 1000.0), 0.0, 65535.0))};
  std::string data;
  for (uint16_t v : w) data += fmt::format("{:02X}{:02X}", v & 0xFFu, v >> 8);
  return "0CFF1080#" + data;
}

EcuModel::EcuModel(const CanParams& p, const EcuErrors& e, JointSource joints, uint64_t seed)
    : p_(p), e_(e), joints_(std::move(joints)), rng_(seed) {}

std::array<double, 4> EcuModel::measure(double t_send_s) {
  // The value of the control cycle `delay` before sending, low-passed on
  // the ECU's 1 ms input grid.
  const double t_meas = std::max(0.0, t_send_s - e_.processing_delay_s);
  if (!started_) {
    y_ = joints_(0.0);
    started_ = true;
  }
  const double tau = e_.filter_time_constant_s;
  const double k = tau > 0.0 ? 1.0 - std::exp(-kEcuStep_s / tau) : 1.0;
  while (t_filter_s_ + kEcuStep_s <= t_meas + 1e-12) {
    t_filter_s_ += kEcuStep_s;
    const auto q = joints_(t_filter_s_);
    for (size_t j = 0; j < 4; ++j) y_[j] += k * (q[j] - y_[j]);
  }
  std::array<double, 4> out{};
  for (size_t j = 0; j < 4; ++j) {
    const bool angle = j < 3;
    const double noise = angle ? p_.angle_noise_deg * kDeg : p_.extension_noise_m;
    const double res = angle ? p_.angle_resolution_deg * kDeg : p_.extension_resolution_m;
    const double v = e_.offset[j] + (1.0 + e_.scale[j]) * y_[j] + rng_.normal(0.0, noise);
    out[j] = res > 0.0 ? std::nearbyint(v / res) * res : v;
  }
  return out;
}

CanTraffic::CanTraffic(const CanParams& p, const EcuErrors& e, EcuModel::JointSource joints, uint64_t seed)
    : p_(p), ecu_(p, e, std::move(joints), stream_seed(seed, 1)), rng_(stream_seed(seed, 2)) {
  const double ecu_period = 1.0 / (p.rate_hz * (1.0 + e.crystal_ppm * 1e-6));
  sources_.push_back({rng_.uniform(0.0, ecu_period), ecu_period, kEcu});
  if (p.other_traffic_hz > 0) {
    auto add = [&](double rate_hz, int kind) {
      if (rate_hz > 0) sources_.push_back({rng_.uniform(0.0, 1.0 / rate_hz), 1.0 / rate_hz, kind});
    };
    add(p.other_ecu_rate_hz, kOtherEcu);
    add(p.other_traffic_hz, kEngine);
    add(1.0, kEngineTemp);
    if (p.dm1_period_s > 0) add(1.0 / p.dm1_period_s, kDm1);
    sources_.push_back({rng_.uniform(0.0, 0.002), 1e300, kClaims});
  }
}

bool CanTraffic::dropped(double t) {
  if (p_.dropout_rate_per_s <= 0) return false;
  while (t > dropout_end_s_) {
    dropout_start_s_ = std::max(dropout_end_s_, 0.0) + rng_.exponential(1.0 / p_.dropout_rate_per_s);
    dropout_end_s_ = dropout_start_s_ + rng_.uniform(p_.dropout_s);
  }
  return t >= dropout_start_s_;
}

std::string CanTraffic::payload(int kind, double t) {
  switch (kind) {
    case kEcu: {
      const auto q = ecu_.measure(t);
      return ecu_frame_text(q[0], q[1], q[2], q[3]);
    }
    case kOtherEcu: {
      // Another controller's PGN 0xFF10 (SA 0x81): a counter and its own values.
      ++other_counter_;
      std::vector<uint8_t> d(8);
      d[0] = other_counter_;
      for (size_t i = 1; i < 8; ++i) d[i] = static_cast<uint8_t>(rng_.next_u64() >> 56);
      return "0CFF1081#" + hex(d);
    }
    case kEngine: {
      // EEC1 from the engine (SA 0x00): engine speed ~1500 rpm at 0.125 rpm/bit.
      const auto rpm = static_cast<uint16_t>(std::llround((1500.0 + rng_.normal(0.0, 5.0)) / 0.125));
      return fmt::format("0CF00400#F07D7D{:02X}{:02X}FFFFFF", rpm & 0xFFu, rpm >> 8);
    }
    case kEngineTemp: {
      const auto coolant = static_cast<uint8_t>(40 + 82 + static_cast<int>(rng_.uniform(0.0, 2.0)));  // +40 offset
      return fmt::format("18FEEE00#{:02X}FFFFFFFFFFFFFF", coolant);
    }
    case kDm1: {
      // BAM announce: 0x20, size 10 bytes, 2 packets, 0xFF, PGN 0xFECA (DM1) little-endian.
      // The data packets follow 50 ms apart (J1939-21).
      pending_.push_back({t + 0.050, "1CEBFF80#0104FF1234560103"});
      pending_.push_back({t + 0.100, "1CEBFF80#02FFFFFFFFFFFFFF"});
      return "1CECFF80#200A0002FFCAFE00";
    }
    default: {
      // Address claims (PGN 60928) of the ECU and of the other controller.
      pending_.push_back({t + 0.0007, "18EEFF81#0200A04A008100A0"});
      return "18EEFF80#0100204A008100A0";
    }
  }
}

CanFrame CanTraffic::next() {
  while (true) {
    // The earliest of the periodic sources and the pending packets.
    auto src = std::min_element(sources_.begin(), sources_.end(),
                                [](const Source& a, const Source& b) { return a.next_s < b.next_s; });
    auto pend = std::min_element(pending_.begin(), pending_.end(),
                                 [](const CanFrame& a, const CanFrame& b) { return a.t_s < b.t_s; });
    CanFrame f;
    if (pend != pending_.end() && pend->t_s <= src->next_s) {
      f = *pend;
      pending_.erase(pend);
    } else {
      f.t_s = src->next_s;
      f.frame = payload(src->kind, src->next_s);
      src->next_s += src->period_s;
    }
    // The adapter's stamp: bus time plus its latency and jitter, never
    // before the previous stamp (one receive queue).
    double stamp = f.t_s + p_.latency_s + rng_.uniform(0.0, p_.jitter_s);
    stamp = std::max(stamp, last_stamp_s_ + 1e-6);
    if (dropped(stamp)) continue;
    last_stamp_s_ = stamp;
    f.t_s = stamp;
    return f;
  }
}

}  // namespace boomsense::sim
