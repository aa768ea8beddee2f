#include "boomsense/can/candump.hpp"

#include "boomsense/protocol/files.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace boomsense::can {
namespace {

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_valid_fd_length(size_t n) noexcept {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

// "(SECONDS.FRACTION)" -> microseconds; the fraction may have 1..9 digits
// (candump writes 6); digits beyond the microsecond are truncated.
bool parse_timestamp(std::string_view s, int64_t& t_us) noexcept {
  if (s.size() < 4 || s.front() != '(' || s.back() != ')') return false;
  s = s.substr(1, s.size() - 2);
  const size_t dot = s.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot > 12) return false;
  const std::string_view whole = s.substr(0, dot);
  const std::string_view frac = s.substr(dot + 1);
  if (frac.empty() || frac.size() > 9) return false;
  int64_t sec = 0;
  for (char c : whole) {
    if (c < '0' || c > '9') return false;
    sec = sec * 10 + (c - '0');
  }
  int64_t us = 0;
  for (size_t i = 0; i < 6; ++i) {
    char c = i < frac.size() ? frac[i] : '0';
    if (c < '0' || c > '9') return false;
    us = us * 10 + (c - '0');
  }
  for (size_t i = 6; i < frac.size(); ++i)
    if (frac[i] < '0' || frac[i] > '9') return false;
  t_us = sec * 1000000 + us;
  return true;
}

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n'))
    s.remove_suffix(1);
  return s;
}

}  // namespace

const char* to_string(CandumpError error) noexcept {
  switch (error) {
    case CandumpError::kOk: return "ok";
    case CandumpError::kSkip: return "blank or comment line";
    case CandumpError::kBadTimestamp: return "missing or malformed timestamp '(seconds.fraction)'";
    case CandumpError::kMissingInterface: return "missing interface name";
    case CandumpError::kMissingSeparator: return "missing '#' between identifier and data";
    case CandumpError::kBadIdentifier: return "identifier is not 3 or 8 hex digits within 29 bits";
    case CandumpError::kBadData: return "data is not an even number of hex digits";
    case CandumpError::kTooLong: return "too many data bytes for the frame type";
    case CandumpError::kBadRemote: return "remote frame DLC is not a digit 0..8";
    case CandumpError::kBadDlcSuffix: return "'_' DLC suffix is not 9..F on an 8-byte frame";
    case CandumpError::kTrailingCharacters: return "unexpected characters after the frame";
  }
  return "unknown error";
}

CandumpError parse_candump_line(std::string_view line, CandumpRecord& out) {
  line = trim(line);
  if (line.empty() || line.front() == '#') return CandumpError::kSkip;

  const size_t ts_end = line.find(' ');
  if (ts_end == std::string_view::npos) return CandumpError::kBadTimestamp;
  CanFrame f;
  if (!parse_timestamp(line.substr(0, ts_end), f.t_us)) return CandumpError::kBadTimestamp;

  std::string_view rest = trim(line.substr(ts_end));
  const size_t if_end = rest.find_first_of(" \t");
  if (rest.empty() || if_end == std::string_view::npos) return CandumpError::kMissingInterface;
  const std::string_view interface = rest.substr(0, if_end);
  std::string_view frame_text = trim(rest.substr(if_end));
  // candump -l may append a direction/flags field (e.g. " R" or " T"); frames
  // themselves never hold a blank.
  if (const size_t blank = frame_text.find_first_of(" \t"); blank != std::string_view::npos) {
    const std::string_view tail = trim(frame_text.substr(blank));
    if (tail != "R" && tail != "T") return CandumpError::kTrailingCharacters;
    frame_text = frame_text.substr(0, blank);
  }

  const size_t hash = frame_text.find('#');
  if (hash == std::string_view::npos) return CandumpError::kMissingSeparator;
  const std::string_view id_text = frame_text.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) return CandumpError::kBadIdentifier;
  uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) return CandumpError::kBadIdentifier;
    id = (id << 4) | static_cast<uint32_t>(v);
  }
  if (id_text.size() == 3) {
    if (id > kStandardIdMask) return CandumpError::kBadIdentifier;
  } else {
    f.extended = true;
    // can-utils prints an error frame as an 8-digit id with CAN_ERR_FLAG.
    if ((id & 0x20000000u) != 0) {
      f.error = true;
      f.extended = false;
      id &= kExtendedIdMask;
    } else if (id > kExtendedIdMask) {
      return CandumpError::kBadIdentifier;
    }
  }
  f.id = id;

  std::string_view data = frame_text.substr(hash + 1);
  size_t max_len = kClassicMaxLen;
  if (!data.empty() && data.front() == '#') {
    // CAN FD: one hex flags nibble, then the data.
    if (data.size() < 2) return CandumpError::kBadData;
    const int flags = hex_value(data[1]);
    if (flags < 0) return CandumpError::kBadData;
    f.fd = true;
    f.fd_flags = static_cast<uint8_t>(flags);
    max_len = kFdMaxLen;
    data.remove_prefix(2);
  } else if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    f.remote = true;
    data.remove_prefix(1);
    if (data.empty()) {
      f.len = 0;
    } else if (data.size() == 1 && data[0] >= '0' && data[0] <= '8') {
      f.len = static_cast<uint8_t>(data[0] - '0');
    } else {
      return CandumpError::kBadRemote;
    }
    out.frame = f;
    out.interface.assign(interface);
    return CandumpError::kOk;
  }

  size_t n = 0;
  size_t i = 0;
  while (i < data.size()) {
    if (data[i] == '.') {
      ++i;
      continue;
    }
    if (data[i] == '_') break;
    if (i + 1 >= data.size()) return CandumpError::kBadData;
    const int hi = hex_value(data[i]);
    const int lo = hex_value(data[i + 1]);
    if (hi < 0 || lo < 0) return CandumpError::kBadData;
    if (n >= max_len) return CandumpError::kTooLong;
    f.data[n++] = static_cast<uint8_t>((hi << 4) | lo);
    i += 2;
  }
  if (i < data.size()) {
    // "_X": raw DLC 9..15 of a classic 8-byte frame (len8_dlc).
    if (f.fd || n != 8 || data.size() - i != 2) return CandumpError::kBadDlcSuffix;
    const int dlc = hex_value(data[i + 1]);
    if (dlc < 9) return CandumpError::kBadDlcSuffix;
  }
  if (f.fd && !is_valid_fd_length(n)) return CandumpError::kTooLong;
  f.len = static_cast<uint8_t>(n);
  out.frame = f;
  out.interface.assign(interface);
  return CandumpError::kOk;
}

std::string format_candump_line(const CanFrame& frame, std::string_view interface) {
  // The interface name has no length limit in a log, so it is appended,
  // never formatted into a fixed buffer (fuzz_candump found a name that
  // overran one).
  const long long sec = static_cast<long long>(frame.t_us / 1000000);
  const long long usec = static_cast<long long>(frame.t_us % 1000000);
  char stamp[48];
  const int ns = std::snprintf(stamp, sizeof stamp, "(%010lld.%06lld) ", sec, usec);
  char id[16];
  const int ni = frame.error      ? std::snprintf(id, sizeof id, " %08X#", frame.id | 0x20000000u)
                 : frame.extended ? std::snprintf(id, sizeof id, " %08X#", frame.id & kExtendedIdMask)
                                  : std::snprintf(id, sizeof id, " %03X#", frame.id & kStandardIdMask);
  std::string line(stamp, ns > 0 ? static_cast<size_t>(ns) : 0);
  line.append(interface);
  line.append(id, ni > 0 ? static_cast<size_t>(ni) : 0);
  if (frame.remote) {
    line += 'R';
    if (frame.len > 0) line += static_cast<char>('0' + (frame.len > 8 ? 8 : frame.len));
    return line;
  }
  static constexpr char kHex[] = "0123456789ABCDEF";
  if (frame.fd) {
    line += '#';
    line += kHex[frame.fd_flags & 0xF];
  }
  const size_t len = frame.len > kFdMaxLen ? kFdMaxLen : frame.len;
  for (size_t i = 0; i < len; ++i) {
    line += kHex[frame.data[i] >> 4];
    line += kHex[frame.data[i] & 0xF];
  }
  return line;
}

CandumpReader::CandumpReader(const std::filesystem::path& path, CandumpBadLine policy)
    : path_(path), in_(path), policy_(policy) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw protocol::ParseError(path, 0, "is a directory, not a CAN log");
  if (!in_) throw protocol::ParseError(path, 0, std::string("cannot open CAN log: ") + std::strerror(errno));
}

std::optional<CandumpRecord> CandumpReader::next() {
  CandumpRecord record;
  while (std::getline(in_, line_)) {
    ++line_number_;
    const CandumpError e = parse_candump_line(line_, record);
    if (e == CandumpError::kOk) {
      ++frames_;
      return record;
    }
    if (e == CandumpError::kSkip) continue;
    const protocol::ParseError error(path_, line_number_, to_string(e));
    if (policy_ == CandumpBadLine::kFail) throw error;
    if (bad_lines_++ == 0) first_bad_line_ = error.what();
  }
  if (in_.bad()) throw protocol::ParseError(path_, 0, "read error");
  return std::nullopt;
}

}  // namespace boomsense::can
