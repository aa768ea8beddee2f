#include "boomsense/protocol/recording.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace bp = boomsense::protocol;
namespace fs = std::filesystem;

namespace {
bp::RecordingRow sample_row() {
  bp::RecordingRow row;
  row.frame.serial = 1193046;
  row.frame.accel_raw[0] = -32768;
  row.frame.accel_raw[1] = 12;
  row.frame.accel_raw[2] = 4096;
  row.frame.gyro_raw[0] = 32767;
  row.frame.gyro_raw[1] = -1;
  row.frame.gyro_raw[2] = 0;
  row.frame.temp_raw = -2500;
  row.frame.device_us = 4294967295u;
  row.send_time_us = 1700000000000001LL;
  row.recv_time_us = 1700000000999999LL;
  return row;
}

// The row, or nullopt for a blank/comment line; a malformed line fails the test.
std::optional<bp::RecordingRow> parse(std::string_view line) {
  bp::RecordingRow row;
  const bp::RowError e = bp::parse_recording_row(line, row);
  EXPECT_TRUE(e == bp::RowError::kOk || e == bp::RowError::kNoRow) << line;
  if (e != bp::RowError::kOk) return std::nullopt;
  return row;
}

std::string error_of(std::string_view line) {
  bp::RecordingRow row;
  bp::RowErrorDetail d;
  return bp::parse_recording_row(line, row, &d) == bp::RowError::kOk ? "" : bp::describe(d);
}

fs::path temp_dir() {
  fs::path dir = fs::temp_directory_path() / ("boomsense_rec_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}
}  // namespace

TEST(Recording, FormatsThirteenTabSeparatedColumnsWithoutTrailingBlanks) {
  const std::string line = bp::format_recording_row(sample_row());
  ASSERT_FALSE(line.empty());
  EXPECT_EQ(line.back(), '\n');
  EXPECT_NE(line[line.size() - 2], ' ');
  EXPECT_EQ(std::count(line.begin(), line.end(), '\t'), 12);
  EXPECT_EQ(line,
            "-32768\t    12\t  4096\t 32767\t    -1\t     0\t -2500\t 1193046\t1700000000\t     "
            "1\t1700000000\t999999\t4294967295\n");
}

TEST(Recording, FieldsLineUpOnEightColumnTabStops) {
  // Each column has a fixed width whatever its value, so with 8-column tabs
  // every column starts at the same screen position on every line.
  const auto screen_starts = [](const std::string& line) {
    std::vector<size_t> starts{0};
    size_t col = 0;
    for (char c : line) {
      if (c == '\t') {
        col = (col / 8 + 1) * 8;
        starts.push_back(col);
      } else if (c != '\n') {
        ++col;
      }
    }
    return starts;
  };
  bp::RecordingRow small;
  small.frame.serial = 1;
  EXPECT_EQ(screen_starts(bp::format_recording_row(small)), screen_starts(bp::format_recording_row(sample_row())));
}

TEST(Recording, ParsesWhatItFormats) {
  const bp::RecordingRow row = sample_row();
  const auto parsed = parse(bp::format_recording_row(row));
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(*parsed, row);
}

TEST(Recording, SkipsCommentsAndBlankLinesAndToleratesLeadingSpaces) {
  EXPECT_FALSE(parse("# a comment").has_value());
  EXPECT_FALSE(parse("   # indented comment").has_value());
  EXPECT_FALSE(parse("").has_value());
  EXPECT_FALSE(parse("   \t ").has_value());
  const auto row = parse("  1\t 2\t3\t4\t5\t6\t7\t  8\t9\t10\t11\t12\t13\r");
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->frame.serial, 8u);
  EXPECT_EQ(row->send_time_us, 9000010);
  EXPECT_EQ(row->frame.device_us, 13u);
}

TEST(Recording, FoldsUnsignedTemperatureOfOldRecordingsIntoRange) {
  const auto row = parse("0\t0\t0\t0\t0\t0\t63036\t1\t0\t0\t0\t0\t0");
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->frame.temp_raw, 63036 - 65536);
}

TEST(Recording, RejectsMalformedLinesWithATypedErrorAndAReason) {
  EXPECT_EQ(error_of("1\t2\t3"), "expected 13 tab-separated columns, found 3");
  EXPECT_EQ(error_of("0\t0\t0\t0\t0\t0\t0\t1\t0\t0\t0\t0\t0\t0"), "more than 13 tab-separated columns");
  EXPECT_EQ(error_of("40000\t0\t0\t0\t0\t0\t0\t1\t0\t0\t0\t0\t0"), "column ax is not an int16: '40000'");
  EXPECT_EQ(error_of("0\t0\t0\t0\tx\t0\t0\t1\t0\t0\t0\t0\t0"), "column gy is not an int16: 'x'");
  EXPECT_EQ(error_of("0\t0\t0\t0\t0\t0\t0\t16777216\t0\t0\t0\t0\t0"),
            "column serial is not a 24-bit decimal: '16777216'");
  EXPECT_EQ(error_of("0\t0\t0\t0\t0\t0\t0\t1\t0\t1000000\t0\t0\t0"), "microsecond column out of range 0..999999");
  EXPECT_EQ(error_of("0\t0\t0\t0\t0\t0\t0\t1\t0\t0\t-1\t0\t0"),
            "column recv_s is not an integer 0..9223372036853: '-1'");
  EXPECT_EQ(error_of("0\t0\t0\t0\t0\t0\t0\t1\t0\t0\t0\t0\t4294967296"), "column usec is not a uint32: '4294967296'");
  EXPECT_EQ(error_of("0\t0\t0\t0\t0\t0\t0\t1\t0\t\t0\t0\t5"), "column send_us is not an integer 0..999999: ''");
  bp::RecordingRow row;
  EXPECT_EQ(bp::parse_recording_row("0\t0\t0\t0\t0\t0\t70000\t1\t0\t0\t0\t0\t0", row), bp::RowError::kBadTemperature);
}

TEST(Recording, GivenARowSplitAcrossTheReadersBlocksThenEveryRowIsReadOnce) {
  // 30000 rows (3 MB, three 1 MiB blocks) and a last line without LF.
  const fs::path path = temp_dir() / "blocks.tsv";
  bp::RecordingRow row = sample_row();
  {
    std::ofstream out(path);
    for (uint32_t i = 0; i < 30000; ++i) {
      row.frame.device_us = i;
      std::string text = bp::format_recording_row(row);
      if (i == 29999) text.pop_back();
      out << text;
    }
  }
  bp::RecordingReader reader(path);
  uint32_t n = 0;
  while (auto r = reader.next()) {
    ASSERT_EQ(r->frame.device_us, n);
    ++n;
  }
  EXPECT_EQ(n, 30000u);
  EXPECT_EQ(reader.bytes_read(), fs::file_size(path));
  fs::remove(path);
}

TEST(Recording, ReaderNamesFileAndLineOfABadLine) {
  const fs::path path = temp_dir() / "bad.tsv";
  {
    std::ofstream out(path);
    out << "# header\n"
        << bp::format_recording_row(sample_row()) << "garbage line\n"
        << bp::format_recording_row(sample_row());
  }
  bp::RecordingReader strict(path);
  EXPECT_TRUE(strict.next().has_value());
  try {
    strict.next();
    FAIL() << "expected RecordingError";
  } catch (const bp::RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.tsv:3:"), std::string::npos) << e.what();
  }
  bp::RecordingReader tolerant(path, bp::BadLinePolicy::kSkipAndCount);
  int rows = 0;
  while (tolerant.next()) ++rows;
  EXPECT_EQ(rows, 2);
  EXPECT_EQ(tolerant.bad_lines(), 1u);
  EXPECT_NE(tolerant.first_bad_line().find(":3:"), std::string::npos);
}

TEST(Recording, MissingFileIsAnErrorNamingIt) {
  EXPECT_THROW(bp::RecordingReader("/nonexistent/x.tsv"), bp::RecordingError);
}

TEST(Recording, CreateNewFileNeverOverwrites) {
  const fs::path dir = temp_dir();
  const std::string base = (dir / "rec").string();
  fs::remove(base + ".tsv");
  fs::remove(base + "-1.tsv");
  int fd1 = -1, fd2 = -1;
  const fs::path p1 = bp::create_new_file(base, ".tsv", fd1);
  const fs::path p2 = bp::create_new_file(base, ".tsv", fd2);
  EXPECT_EQ(p1, base + ".tsv");
  EXPECT_EQ(p2, base + "-1.tsv");
  ::close(fd1);
  ::close(fd2);
  int fd3 = -1;
  EXPECT_THROW(bp::create_new_file("/nonexistent/dir/rec", ".tsv", fd3), std::runtime_error);
  fs::remove_all(dir);
}

TEST(Recording, TimestampedNameUsesLocalTime) {
  const std::string name = bp::timestamped_name("out/run", 0);
  EXPECT_EQ(name.rfind("out/run_19", 0), 0u) << name;
  EXPECT_EQ(name.size(), std::string("out/run_YYYYmmdd-HHMMSS").size());
}

TEST(PathComment, GivenTheContractFormThenItParsesAndFormatsBack) {
  const bp::PathDelayComment c{1193046, 412};
  EXPECT_EQ(bp::format_path_comment(c), "# path 1193046 min_delay_us 412");
  EXPECT_EQ(bp::parse_path_comment("# path 1193046 min_delay_us 412"), c);
  EXPECT_EQ(bp::parse_path_comment("  #\tpath  1193046\tmin_delay_us  412 \r\n"), c) << "any blanks between words";
  for (const char* other :
       {"# path 1193046 min_delay_us", "# path x min_delay_us 412", "# path 1193046 delay_us 412",
        "# path 16777216 min_delay_us 1", "# path 1 min_delay_us 1.5", "# note", "", "# path 1 min_delay_us 2 extra"})
    EXPECT_FALSE(bp::parse_path_comment(other).has_value()) << other;
}

TEST(PathComment, GivenARecordingWithPathLinesThenTheReaderHandsEachOnBeforeTheRowAfterIt) {
  const fs::path dir = temp_dir();
  const fs::path p = dir / "path.tsv";
  const bp::RecordingRow row = sample_row();
  {
    std::ofstream out(p);
    out << "# path 1193046 min_delay_us 150\n"
        << bp::format_recording_row(row) << "# something else\n"
        << "# path 1193047 min_delay_us 500\n"
        << bp::format_recording_row(row);
  }
  bp::RecordingReader reader(p);
  std::vector<std::pair<uint64_t, bp::PathDelayComment>> seen;  // (rows read before it, comment)
  uint64_t rows = 0;
  reader.set_path_delay_sink([&](const bp::PathDelayComment& c) { seen.emplace_back(rows, c); });
  while (reader.next()) ++rows;
  EXPECT_EQ(rows, 2u);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].first, 0u);
  EXPECT_EQ(seen[0].second.min_delay_us, 150);
  EXPECT_EQ(seen[1].first, 1u);
  EXPECT_EQ(seen[1].second.serial, 1193047u);
  // and a reader without a sink reads the same rows
  bp::RecordingReader plain(p);
  int n = 0;
  while (plain.next()) ++n;
  EXPECT_EQ(n, 2);
  fs::remove_all(dir);
}
