// What every fuzz target of fuzz/ shares: the property check, a scratch file
// for readers that take a path, and line counting for "the error names a
// line that exists".
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

#include <unistd.h>

namespace boomsense::fuzz {

// A property every input must keep. A failure aborts, so libFuzzer saves
// the input as a crash and the replay driver fails its ctest.
[[noreturn]] inline void property_failed(const char* what, const char* file, int line, std::string_view detail) {
  std::fprintf(stderr, "%s:%d: fuzz property failed: %s%s%.*s\n", file, line, what, detail.empty() ? "" : ": ",
               static_cast<int>(detail.size()), detail.data());
  std::abort();
}
#define FUZZ_CHECK(cond, detail) \
  ((cond) ? static_cast<void>(0) : ::boomsense::fuzz::property_failed(#cond, __FILE__, __LINE__, (detail)))

inline std::string_view as_text(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Lines of `text` as a reader counts them: a last line without LF counts, an
// empty input has none.
inline uint64_t line_count(std::string_view text) {
  uint64_t n = 0;
  for (const char c : text) n += c == '\n' ? 1 : 0;
  if (!text.empty() && text.back() != '\n') ++n;
  return n;
}

// Calls each(line, line_no) for the lines of `text` as std::getline splits
// them (a reader's way: LF ends a line, a CR before it is the parser's; no
// empty line after a final LF), numbered from 1.
template <class Each>
void for_each_line(std::string_view text, Each&& each) {
  uint64_t line_no = 0;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    each(text.substr(start, end - start), ++line_no);
    start = end + 1;
  }
}

// True when `line` (1-based; 0: the file as a whole) is a line an editor
// shows for `text`: one of its lines, or the empty line after a final LF
// (or of an empty file) where a reader reports "unexpected end".
inline bool line_exists(uint64_t line, std::string_view text) {
  const bool open_last = text.empty() || text.back() == '\n';
  return line <= line_count(text) + (open_last ? 1 : 0);
}

// What every reader's error must be: one line that starts with the name the
// reader was given for its input.
inline void check_one_line_error(std::string_view what, std::string_view file) {
  FUZZ_CHECK(what.substr(0, file.size()) == file && what.find('\n') == std::string_view::npos,
             "not a one-line error naming the file: " + std::string(what));
}

// The same for a ParseError (protocol/files.hpp; any type with what() and
// line()), and the line it names (if any) is one the input has.
template <class Error>
void check_parse_error(const Error& e, std::string_view file, std::string_view text) {
  check_one_line_error(e.what(), file);
  FUZZ_CHECK(line_exists(e.line(), text), "the error names a line not in the input: " + std::string(e.what()));
}

// The first half of every reader's target: `parse()` on the input either
// accepts it (its value) or refuses it with an Error (the reader's
// ParseError) that check_parse_error accepts (nullopt). Any other exception
// is a property failure.
template <class Error, class Parse>
auto parsed_or_refused(std::string_view file, std::string_view text, Parse&& parse)
    -> std::optional<std::invoke_result_t<Parse&>> {
  try {
    return parse();
  } catch (const Error& e) {
    check_parse_error(e, file, text);
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, std::string("an error that is not the reader's: ") + e.what());
  }
  return std::nullopt;
}

// One file per process under $TMPDIR (the readers of the project take a
// path), rewritten for every input and removed at exit.
class ScratchFile {
 public:
  explicit ScratchFile(std::string_view name, std::string_view extension = "") {
    // $TMPDIR, else /dev/shm where it exists: the calibration writers
    // fsync, which costs nothing on a tmpfs.
    const char* dir = std::getenv("TMPDIR");
    std::error_code ec;
    const std::filesystem::path base = dir != nullptr && *dir != '\0'                  ? dir
                                       : std::filesystem::is_directory("/dev/shm", ec) ? "/dev/shm"
                                                                                       : "/tmp";
    path_ = base / ("boomsense-fuzz-" + std::string(name) + "-" + std::to_string(::getpid()) + std::string(extension));
  }
  ~ScratchFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  const std::filesystem::path& write(std::string_view bytes) const {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    // An empty input may come as a null pointer: fwrite must not see it (UBSan).
    const bool written =
        f != nullptr && (bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size());
    if (f == nullptr || !written || std::fclose(f) != 0) {
      std::fprintf(stderr, "fuzz: cannot write scratch file %s\n", path_.c_str());
      std::abort();
    }
    return path_;
  }
  const std::filesystem::path& path() const { return path_; }
  std::string read() const {
    std::string out;
    if (std::FILE* f = std::fopen(path_.c_str(), "rb")) {
      char buffer[4096];
      size_t n;
      while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) out.append(buffer, n);
      std::fclose(f);
    }
    return out;
  }

 private:
  std::filesystem::path path_;
};

// The round trip of a reader with a writer: `value` written to `file`, read
// back and written again. Callers compare the two files as their format
// allows (to the byte, or as JSON within a tolerance).
struct TwoWrites {
  std::string first, second;
};
template <class T, class Write, class Read>
TwoWrites write_read_write(const ScratchFile& file, const T& value, Write&& write, Read&& read) {
  write(value, file.path());
  TwoWrites w{file.read(), {}};
  write(read(file.path()), file.path());
  w.second = file.read();
  return w;
}

// A reader's whole target: `parse(text, name)` accepts the input, and
// `check(value)` then asserts the properties of what it accepted, or it
// refuses the input as parsed_or_refused requires.
template <class Error, class Parse, class Check>
int text_reader_target(const char* name, const uint8_t* data, size_t size, Parse&& parse, Check&& check) {
  const std::string_view text = as_text(data, size);
  if (const auto value = parsed_or_refused<Error>(name, text, [&] { return parse(text, name); })) check(*value);
  return 0;
}

// The same for a reader that takes a path: the input is written to `input`
// first, and an error must name that file.
template <class Error, class Read, class Check>
int file_reader_target(const ScratchFile& input, const uint8_t* data, size_t size, Read&& read, Check&& check) {
  const std::string_view text = as_text(data, size);
  if (const auto value = parsed_or_refused<Error>(input.path().string(), text, [&] { return read(input.write(text)); }))
    check(*value);
  return 0;
}

}  // namespace boomsense::fuzz
