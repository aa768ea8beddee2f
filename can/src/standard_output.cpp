#include "boomsense/can/standard_output.hpp"

#include <algorithm>
#include <cmath>

#include "boomsense/can/j1939.hpp"

namespace boomsense::can {

namespace {

// Raw counts of a value: (value - offset) / resolution, rounded, within the
// parameter's valid range (J1939-71: the top 1/64 of each width holds the
// error and not-available indicators). NaN or absent: all ones.
uint32_t counts(std::optional<double> value, double resolution, double offset, uint32_t valid_max) noexcept {
  if (!value || !std::isfinite(*value)) return 0xFFFFFFFFu;
  const double c = std::round((*value - offset) / resolution);
  return static_cast<uint32_t>(std::clamp(c, 0.0, static_cast<double>(valid_max)));
}

void put(Payload8& p, size_t at, size_t bytes, uint32_t raw) noexcept {
  for (size_t b = 0; b < bytes; ++b) p[at + b] = static_cast<uint8_t>((raw >> (8 * b)) & 0xFFu);
}

unsigned fom_bits(FigureOfMerit f) noexcept { return static_cast<unsigned>(f) & 0x3u; }

// 0.5 ms per bit, 0..125 ms (250 counts); an older estimate says 125 ms.
uint8_t latency_counts(double latency_s) noexcept {
  if (!std::isfinite(latency_s) || latency_s < 0) return 0;
  return static_cast<uint8_t>(std::min(250.0, std::round(latency_s * 1e3 / 0.5)));
}

// The figure of merit to send with a value: not available when it is.
FigureOfMerit with_value(FigureOfMerit f, bool present) noexcept { return present ? f : FigureOfMerit::kNotAvailable; }

bool present(std::optional<double> v) noexcept { return v.has_value() && std::isfinite(*v); }

}  // namespace

FigureOfMerit figure_of_merit(bool available, bool stale, bool extrapolated) noexcept {
  if (!available) return FigureOfMerit::kNotAvailable;
  if (stale) return FigureOfMerit::kError;
  if (extrapolated) return FigureOfMerit::kDegraded;
  return FigureOfMerit::kFullyFunctional;
}

Payload8 encode_ssi2(const SlopeReading& r) noexcept {
  Payload8 p{};
  put(p, 0, 3, counts(r.pitch_deg, 1.0 / 32768.0, -250.0, 0xFAFFFFu));
  put(p, 3, 3, counts(r.roll_deg, 1.0 / 32768.0, -250.0, 0xFAFFFFu));
  const unsigned comp = r.compensated ? 0x1u : 0x0u;
  p[6] = static_cast<uint8_t>(comp | (fom_bits(with_value(r.pitch_fom, present(r.pitch_deg))) << 2u) | (comp << 4u) |
                              (fom_bits(with_value(r.roll_fom, present(r.roll_deg))) << 6u));
  p[7] = latency_counts(r.latency_s);
  return p;
}

Payload8 encode_ari(const RateReading& r) noexcept {
  Payload8 p{};
  put(p, 0, 2, counts(r.pitch_degps, 1.0 / 128.0, -250.0, 0xFAFFu));
  put(p, 2, 2, counts(r.roll_degps, 1.0 / 128.0, -250.0, 0xFAFFu));
  put(p, 4, 2, counts(r.yaw_degps, 1.0 / 128.0, -250.0, 0xFAFFu));
  p[6] = static_cast<uint8_t>(fom_bits(with_value(r.fom, present(r.pitch_degps))) |
                              (fom_bits(with_value(r.fom, present(r.roll_degps))) << 2u) |
                              (fom_bits(with_value(r.fom, present(r.yaw_degps))) << 4u) | 0xC0u);
  p[7] = latency_counts(r.latency_s);
  return p;
}

Payload8 encode_accs(const AccelerationReading& r) noexcept {
  Payload8 p{};
  put(p, 0, 2, counts(r.lateral_mps2, 0.01, -320.0, 0xFAFFu));
  put(p, 2, 2, counts(r.longitudinal_mps2, 0.01, -320.0, 0xFAFFu));
  put(p, 4, 2, counts(r.vertical_mps2, 0.01, -320.0, 0xFAFFu));
  p[6] = static_cast<uint8_t>(fom_bits(with_value(r.fom, present(r.lateral_mps2))) |
                              (fom_bits(with_value(r.fom, present(r.longitudinal_mps2))) << 2u) |
                              (fom_bits(with_value(r.fom, present(r.vertical_mps2))) << 4u) | 0xC0u);
  p[7] = 0xFF;
  return p;
}

CanFrame standard_frame(uint32_t pgn, uint8_t priority, uint8_t source, const Payload8& data, int64_t t_us) noexcept {
  CanFrame f = j1939_frame(J1939Id{priority, pgn, source, kGlobalAddress}, 8, t_us);
  std::copy(data.begin(), data.end(), f.data.begin());
  return f;
}

std::optional<Request> decode_request(const CanFrame& frame) noexcept {
  if (!frame.extended || frame.remote || frame.error || frame.len < 3) return std::nullopt;
  const J1939Id id = decode_j1939_id(frame.id);
  if (id.pgn != kPgnRequest) return std::nullopt;
  Request r;
  r.pgn = get_pgn(&frame.data[0]) & kPgnMask;
  r.requester = id.source;
  r.destination = id.destination;
  return r;
}

CanFrame request_frame(uint32_t pgn, uint8_t requester, uint8_t destination, int64_t t_us) noexcept {
  CanFrame f = j1939_frame(J1939Id{6, kPgnRequest, requester, destination}, 3, t_us);
  put_pgn(&f.data[0], pgn);
  return f;
}

CanFrame nack_frame(uint8_t source, uint8_t requester, uint32_t pgn, int64_t t_us) noexcept {
  CanFrame f = j1939_frame(J1939Id{6, kPgnAcknowledgement, source, kGlobalAddress}, 8, t_us);
  f.data[0] = 1;  // control byte: negative acknowledgement
  f.data[1] = 0xFF;  // group function value: not applicable
  f.data[2] = 0xFF;
  f.data[3] = 0xFF;
  f.data[4] = requester;
  put_pgn(&f.data[5], pgn);
  return f;
}

std::vector<uint8_t> addressed(const Request& request, const std::vector<uint8_t>& ours) {
  if (request.destination == kGlobalAddress) return ours;
  if (std::find(ours.begin(), ours.end(), request.destination) != ours.end()) return {request.destination};
  return {};
}

}  // namespace boomsense::can
