// The pose in J1939's standard messages (issue 27, docs/can-output.md): each
// boom segment's unit appears on the bus as a slope sensor, as an
// inclinometer or an IMU of a machine-control system would:
//   Slope Sensor Information 2 (SSI2, PGN 61481 = 0xF029), 8 bytes:
//     1-3  Pitch Angle Extended Range (SPN 4976), 1/32768 deg/bit, -250 deg
//     4-6  Roll Angle Extended Range (SPN 4977), same scale
//     7.1  pitch compensation (SPN 4978), 7.3 pitch figure of merit (SPN 4979),
//     7.5  roll compensation (SPN 4980), 7.7 roll figure of merit (SPN 4981)
//     8    roll and pitch measurement latency (SPN 4982), 0.5 ms/bit
//   Angular Rate Information (ARI, PGN 61482 = 0xF02A), 8 bytes:
//     1-2 pitch rate, 3-4 roll rate, 5-6 yaw rate, 1/128 deg/s per bit, -250 deg/s;
//     7.1 / 7.3 / 7.5 their figures of merit; 8 latency, 0.5 ms/bit
//   Acceleration Sensor (ACCS, PGN 61485 = 0xF02D), 8 bytes:
//     1-2 lateral, 3-4 longitudinal, 5-6 vertical, 0.01 m/s^2 per bit, -320 m/s^2;
//     7.1 / 7.3 / 7.5 their figures of merit; 7.7 and 8 not available
// Multi-byte values little-endian; a value beyond a parameter's range is
// saturated to its largest valid raw value (0xFAFF, 0xFAFFFF); an unknown
// one is sent as "not available" (all ones) with figure of merit 11b.
// Figures of merit (2 bits): 00 fully functional, 01 degraded, 10 error,
// 11 not available. Compensation: 00 off, 01 on.
//
// Every sensor sends from its own source address, claimed with its own NAME
// (J1939-81), and answers Request (PGN 59904) for Address Claimed like the
// proprietary pose output does. Wire format only: frames out, time as an
// argument, no sockets.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "boomsense/can/frame.hpp"

namespace boomsense::can {

inline constexpr uint32_t kPgnSlopeSensor2 = 0xF029;  // 61481, SSI2
inline constexpr uint32_t kPgnAngularRate = 0xF02A;   // 61482, ARI
inline constexpr uint32_t kPgnAcceleration = 0xF02D;  // 61485, ACCS
inline constexpr uint32_t kPgnRequest = 0xEA00;       // 59904, J1939-21
inline constexpr uint32_t kPgnAcknowledgement = 0xE800;  // 59392, J1939-21

enum class FigureOfMerit : uint8_t { kFullyFunctional = 0, kDegraded = 1, kError = 2, kNotAvailable = 3 };

// The figure of merit of an estimated angle from the estimator's quality
// flags: no estimate -> not available; a unit it is computed from fell
// silent (stale) -> error; the estimate lies outside the calibration's
// envelope (extrapolated) -> degraded; else fully functional. `extrapolated`
// is the estimator's per-joint flag where it has one (false until then).
FigureOfMerit figure_of_merit(bool available, bool stale, bool extrapolated) noexcept;

struct SlopeReading {
  std::optional<double> pitch_deg, roll_deg;  // nullopt: not available
  FigureOfMerit pitch_fom = FigureOfMerit::kNotAvailable;
  FigureOfMerit roll_fom = FigureOfMerit::kNotAvailable;
  bool compensated = true;  // the estimator removes the boom's own motion from the accelerations
  double latency_s = 0;     // the estimate's age when sent
};

struct RateReading {
  std::optional<double> pitch_degps, roll_degps, yaw_degps;
  FigureOfMerit fom = FigureOfMerit::kNotAvailable;
  double latency_s = 0;
};

struct AccelerationReading {
  std::optional<double> lateral_mps2, longitudinal_mps2, vertical_mps2;
  FigureOfMerit fom = FigureOfMerit::kNotAvailable;
};

using Payload8 = std::array<uint8_t, 8>;
Payload8 encode_ssi2(const SlopeReading& r) noexcept;
Payload8 encode_ari(const RateReading& r) noexcept;
Payload8 encode_accs(const AccelerationReading& r) noexcept;

// One frame of PGN `pgn` (PDU2, broadcast) from `source` at `priority`.
CanFrame standard_frame(uint32_t pgn, uint8_t priority, uint8_t source, const Payload8& data, int64_t t_us) noexcept;

// A Request (PGN 59904) decoded: the PGN asked for, who asks, and to whom
// (kGlobalAddress: every node). nullopt for any other frame.
struct Request {
  uint32_t pgn = 0;
  uint8_t requester = 0;
  uint8_t destination = 0xFF;
};
std::optional<Request> decode_request(const CanFrame& frame) noexcept;

// The frame of a Request for `pgn` from `requester` to `destination`.
CanFrame request_frame(uint32_t pgn, uint8_t requester, uint8_t destination, int64_t t_us) noexcept;

// Negative acknowledgement (PGN 59392, control byte 1) of a request for
// `pgn` that `source` does not send, to the global address with the
// requester's address in byte 5 (J1939-21).
CanFrame nack_frame(uint8_t source, uint8_t requester, uint32_t pgn, int64_t t_us) noexcept;

// Which of the addresses `ours` a request asks to answer: all of them for
// a request to the global address, the one it names otherwise, none when it
// names another node.
std::vector<uint8_t> addressed(const Request& request, const std::vector<uint8_t>& ours);

}  // namespace boomsense::can
