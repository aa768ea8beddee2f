// What the offline subcommands share on the command line: the --attitude
// option and a progress line on stderr.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>

#include "boomsense/can/reference.hpp"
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

// Nothing an input held is dropped without a word (issue 14): these print
// one warning line on stderr, "COMMAND: warning: FILE: ...", with the counts.
// The ECU reference of a CAN log, warning about bad lines (the first one
// named), samples out of order and duplicates.
can::ReferenceLog load_reference(const std::filesystem::path& can_log, const can::ReferenceLayout& layout,
                                 const char* command);
// Samples of `recording` the pipeline did not use (time order, finite values).
void warn_dropped(const pipeline::PipelineStats& stats, const std::filesystem::path& recording, const char* command);

}  // namespace boomsense::tool
