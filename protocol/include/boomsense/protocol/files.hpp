// Host-side file helpers every reader and writer of the project shares.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace boomsense::protocol {

// A malformed or unreadable input file, typed: which file, which line (0:
// the file as a whole) and why. what() is the one-line message
// "FILE:LINE: reason" (or "FILE: reason").
// Header-only, so every reader of the project (crane TOML, CAN logs,
// calibration files, Intel HEX, CSVs, server lists) throws the same type.
class ParseError : public std::runtime_error {
 public:
  ParseError(std::filesystem::path file, uint64_t line, std::string reason)
      : std::runtime_error(file.string() + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + reason),
        file_(std::move(file)),
        line_(line),
        reason_(std::move(reason)) {}
  const std::filesystem::path& file() const { return file_; }
  uint64_t line() const { return line_; }
  const std::string& reason() const { return reason_; }

 private:
  std::filesystem::path file_;
  uint64_t line_;
  std::string reason_;
};

// The 1-based line of byte `offset` in `text` (for parsers that report byte
// positions, such as JSON's).
uint64_t line_of_offset(std::string_view text, size_t offset) noexcept;

// Writes `content` to a temporary file beside `path` (PATH.tmp-PID), flushes
// it to the disk and renames it over `path`: a reader, or a crash, never sees
// half a file, and a failed write leaves any old `path` as it was. Throws
// std::runtime_error "PATH: reason".
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace boomsense::protocol
