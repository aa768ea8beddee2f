// What the offline subcommands share on the command line: the --attitude
// option and a progress line on stderr.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>

#include "boomsense/offline/replay.hpp"

namespace boomsense::tool {

// --attitude improved|broad|paper (default improved: the crane's parameters).
void add_attitude_option(CLI::App& cmd, std::string& value);
offline::AttitudeVariant attitude_variant(const std::string& value);

// --pipeline ours|design-document (default ours): the design document's
// methods throughout, for comparison (docs/performance.md).
void add_pipeline_option(CLI::App& cmd, std::string& value);
offline::PipelineChoice pipeline_choice(const std::string& value);

// "\rREC.tsv: 42 % (N frames)" on stderr when it is a terminal, "done" at
// the end; nothing otherwise.
offline::ReplayProgress progress_line(const std::filesystem::path& recording);

}  // namespace boomsense::tool
