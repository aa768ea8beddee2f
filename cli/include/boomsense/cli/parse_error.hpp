// How every command line of the project reports a bad argument: one line on
// stderr, "PROGRAM: error: REASON (see --help)", and exit status 2 (a usage
// error, as getopt programs do), instead of CLI11's two lines and its own
// internal exit codes (105, 106, ...). --help and --version still print
// their text and exit 0.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <string_view>

namespace boomsense::cli {

inline constexpr int kUsageExit = 2;

inline int exit_for(CLI::App& app, const CLI::ParseError& e, std::string_view program) {
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help, --version
  std::fprintf(stderr, "%.*s: error: %s (see --help)\n", static_cast<int>(program.size()), program.data(), e.what());
  return kUsageExit;
}

}  // namespace boomsense::cli
