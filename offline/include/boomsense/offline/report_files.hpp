// Writing a report::ReportDocument into its folder, never over an input.
#pragma once

#include <filesystem>
#include <vector>

#include "boomsense/report/document.hpp"

namespace boomsense::offline {

// Refuses, before anything is written, an input that lies in `dir` under a
// name the report writes (index.html, summary.txt, *.svg); then creates
// `dir`. Throws std::runtime_error "DIR/NAME: is an input of this command; refusing to
// overwrite it" or "DIR: cannot create output directory".
void prepare_report_folder(const std::filesystem::path& dir, const std::vector<std::filesystem::path>& inputs);

// Writes every file of the document into `dir`, each to a temporary name
// renamed into place. Throws std::runtime_error naming the file.
void write_report(const report::ReportDocument& document, const std::filesystem::path& dir,
                  const std::vector<std::filesystem::path>& inputs);

}  // namespace boomsense::offline
