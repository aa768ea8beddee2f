// Host-side file helpers every writer of the project shares.
#pragma once

#include <filesystem>
#include <string_view>

namespace boomsense::protocol {

// Writes `content` to a temporary file beside `path` (PATH.tmp-PID), flushes
// it to the disk and renames it over `path`: a reader, or a crash, never sees
// half a file, and a failed write leaves any old `path` as it was. Throws
// std::runtime_error "PATH: reason".
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace boomsense::protocol
