// What `replay`, `calib pose` and `calib impacts` share: loading the crane
// configuration and the calibration directory, streaming a recording (with
// an optional CAN reference interleaved by time) through the pipeline, and
// writing CSV outputs without ever touching an input.
#pragma once

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "boomsense/can/reference.hpp"
#include "boomsense/pipeline/calibration_files.hpp"
#include "boomsense/pipeline/pipeline.hpp"

namespace boomsense::tool {

using OfflineInputs = pipeline::PipelineInputs;

// pipeline::load_pipeline_inputs (one copy, shared with the live client).
OfflineInputs load_offline_inputs(const std::filesystem::path& crane_toml, const std::filesystem::path& calib_dir);

// Loads a candump log; throws if it holds no reference message.
can::ReferenceLog load_reference_or_throw(const std::filesystem::path& path);

struct RunSummary {
  uint64_t rows = 0;
  uint64_t bad_lines = 0;
  double first_recv_s = 0, last_recv_s = 0;
};

// Streams REC.tsv through `pipe` in file order; reference samples are pushed
// as the rows' receive time passes them. Progress on stderr when it is a
// terminal. Bad lines are errors naming file and line.
RunSummary run_recording(pipeline::Pipeline& pipe, const std::filesystem::path& recording,
                         const crane::JointReferenceSeries* reference);

// Units 2..5 (the joint angles) must all be in the recording.
void require_angle_units(const pipeline::Pipeline& pipe, const OfflineInputs& in,
                         const std::filesystem::path& recording);

// Opens an output file for writing; refuses one that is one of `inputs`.
std::FILE* open_output(const std::filesystem::path& path, const std::vector<std::filesystem::path>& inputs);

}  // namespace boomsense::tool
