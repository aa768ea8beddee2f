#include "boomsense/protocol/recording.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <ctime>
#include <algorithm>
#include <limits>

namespace boomsense::protocol {
namespace {

constexpr int kColumns = 13;

template <typename T>
bool parse_int(std::string_view field, T& out) {
  const char* first = field.data();
  const char* last = field.data() + field.size();
  auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last;
}

int16_t checked_i16(std::string_view field, const char* name) {
  int32_t v = 0;
  if (!parse_int(field, v) || v < -32768 || v > 32767)
    throw std::invalid_argument(std::string("column ") + name + " is not an int16: '" + std::string(field) + "'");
  return static_cast<int16_t>(v);
}

}  // namespace

std::string format_recording_row(const RecordingRow& row) {
  const ImuFrame& f = row.frame;
  const auto split = [](int64_t t_us, long long& s, long long& us) {
    s = static_cast<long long>(t_us / 1000000);
    us = static_cast<long long>(t_us % 1000000);
    if (us < 0) { us += 1000000; --s; }
  };
  long long send_s, send_us, recv_s, recv_us;
  split(row.send_time_us, send_s, send_us);
  split(row.recv_time_us, recv_s, recv_us);
  std::array<char, 160> buf{};
  const int n = std::snprintf(buf.data(), buf.size(),
                              "%6d\t%6d\t%6d\t%6d\t%6d\t%6d\t%6d\t%8u\t%10lld\t%6lld\t%10lld\t%6lld\t%10u\n",
                              f.accel_raw[0], f.accel_raw[1], f.accel_raw[2], f.gyro_raw[0],
                              f.gyro_raw[1], f.gyro_raw[2], f.temp_raw, f.serial, send_s, send_us,
                              recv_s, recv_us, f.device_us);
  return std::string(buf.data(), static_cast<size_t>(n));
}

std::optional<RecordingRow> parse_recording_line(std::string_view line) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  size_t start = line.find_first_not_of(" \t");
  if (start == std::string_view::npos) return std::nullopt;
  if (line[start] == '#') return std::nullopt;

  std::array<std::string_view, kColumns> fields;
  int count = 0;
  size_t pos = 0;
  while (pos <= line.size()) {
    size_t tab = line.find('\t', pos);
    if (tab == std::string_view::npos) tab = line.size();
    std::string_view field = line.substr(pos, tab - pos);
    const size_t first = field.find_first_not_of(' ');
    field = first == std::string_view::npos ? std::string_view{} : field.substr(first);
    while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
    if (count == kColumns)
      throw std::invalid_argument("more than 13 tab-separated columns");
    fields[static_cast<size_t>(count++)] = field;
    pos = tab + 1;
  }
  if (count != kColumns)
    throw std::invalid_argument("expected 13 tab-separated columns, found " + std::to_string(count));

  static constexpr const char* kNames[kColumns] = {"ax",     "ay",      "az",     "gx",      "gy",
                                                   "gz",     "temp",    "serial", "send_s",  "send_us",
                                                   "recv_s", "recv_us", "usec"};
  RecordingRow row;
  for (int axis = 0; axis < 3; ++axis) {
    row.frame.accel_raw[axis] = checked_i16(fields[static_cast<size_t>(axis)], kNames[axis]);
    row.frame.gyro_raw[axis] = checked_i16(fields[static_cast<size_t>(3 + axis)], kNames[3 + axis]);
  }
  int32_t temp = 0;
  if (!parse_int(fields[6], temp) || temp < -32768 || temp > 65535)
    throw std::invalid_argument("column temp is not a 16-bit integer: '" + std::string(fields[6]) + "'");
  // Old clients printed the temperature as unsigned 16-bit: fold it back.
  if (temp > 32767) temp -= 65536;
  row.frame.temp_raw = static_cast<int16_t>(temp);

  uint32_t serial = 0;
  if (!parse_int(fields[7], serial) || serial > kSerialMask)
    throw std::invalid_argument("column serial is not a 24-bit decimal: '" + std::string(fields[7]) + "'");
  row.frame.serial = serial;

  int64_t t[4] = {};
  for (int i = 0; i < 4; ++i) {
    if (!parse_int(fields[static_cast<size_t>(8 + i)], t[i]) || t[i] < 0)
      throw std::invalid_argument(std::string("column ") + kNames[8 + i] +
                                  " is not a non-negative integer: '" +
                                  std::string(fields[static_cast<size_t>(8 + i)]) + "'");
  }
  if (t[1] > 999999 || t[3] > 999999)
    throw std::invalid_argument("microsecond column out of range 0..999999");
  row.send_time_us = t[0] * 1000000 + t[1];
  row.recv_time_us = t[2] * 1000000 + t[3];

  uint32_t usec = 0;
  if (!parse_int(fields[12], usec))
    throw std::invalid_argument("column usec is not a uint32: '" + std::string(fields[12]) + "'");
  row.frame.device_us = usec;
  return row;
}

std::string format_path_comment(const PathDelayComment& c) {
  return "# path " + std::to_string(c.serial) + " min_delay_us " + std::to_string(c.min_delay_us);
}

std::optional<PathDelayComment> parse_path_comment(std::string_view line) noexcept {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  std::string_view words[5];
  size_t n = 0;
  size_t pos = 0;
  while (pos < line.size()) {
    const size_t start = line.find_first_not_of(" \t", pos);
    if (start == std::string_view::npos) break;
    const size_t end = std::min(line.find_first_of(" \t", start), line.size());
    if (n == 5) return std::nullopt;
    words[n++] = line.substr(start, end - start);
    pos = end;
  }
  if (n != 5 || words[0] != "#" || words[1] != "path" || words[3] != "min_delay_us") return std::nullopt;
  PathDelayComment c;
  if (!parse_int(words[2], c.serial) || c.serial > kSerialMask || !parse_int(words[4], c.min_delay_us))
    return std::nullopt;
  return c;
}

RecordingReader::RecordingReader(const std::filesystem::path& path, BadLinePolicy policy)
    : path_(path), in_(path), policy_(policy) {
  if (!in_) throw RecordingError(path.string() + ": cannot open recording: " + std::strerror(errno));
}

std::optional<RecordingRow> RecordingReader::next() {
  while (std::getline(in_, line_)) {
    ++line_number_;
    if (path_sink_) {
      const size_t first = line_.find_first_not_of(" \t");
      if (first != std::string::npos && line_[first] == '#')
        if (const auto c = parse_path_comment(line_)) path_sink_(*c);
    }
    try {
      if (auto row = parse_recording_line(line_)) return row;
    } catch (const std::invalid_argument& e) {
      const std::string where = path_.string() + ":" + std::to_string(line_number_) + ": " + e.what();
      if (policy_ == BadLinePolicy::kFail) throw RecordingError(where);
      if (bad_lines_++ == 0) first_bad_line_ = where;
    }
  }
  if (in_.bad()) throw RecordingError(path_.string() + ": read error");
  return std::nullopt;
}

uint64_t RecordingReader::bytes_read() {
  const auto pos = in_.tellg();
  return pos < 0 ? 0 : static_cast<uint64_t>(pos);
}

std::filesystem::path create_new_file(const std::string& base, const std::string& extension, int& fd_out) {
  for (int suffix = 0; suffix < 100000; ++suffix) {
    std::string candidate = base + (suffix == 0 ? "" : "-" + std::to_string(suffix)) + extension;
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd >= 0) {
      fd_out = fd;
      return candidate;
    }
    if (errno != EEXIST) throw std::runtime_error(candidate + ": cannot create: " + std::strerror(errno));
  }
  throw std::runtime_error(base + extension + ": no free name");
}

std::string timestamped_name(const std::string& name, std::time_t now) {
  std::tm local{};
  localtime_r(&now, &local);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &local);
  return name + "_" + stamp;
}

}  // namespace boomsense::protocol
