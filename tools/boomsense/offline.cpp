#include "offline.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace boomsense::tool {

void add_attitude_option(CLI::App& cmd, std::string& value) {
  cmd.add_option("--attitude", value,
                 "Attitude filter: improved (default; 1 s low-pass for cranes), broad (improved with the 3 s "
                 "low-pass tuned on BROAD) or paper (Hyyti and Visala 2015 as published)")
      ->check(CLI::IsMember({"improved", "broad", "paper"}));
}

offline::AttitudeVariant attitude_variant(const std::string& value) {
  if (value == "paper") return offline::AttitudeVariant::kPaper;
  if (value == "broad") return offline::AttitudeVariant::kBroad;
  return offline::AttitudeVariant::kCrane;
}

void add_pipeline_option(CLI::App& cmd, std::string& value) {
  cmd.add_option("--pipeline", value,
                 "ours (default) or design-document: the design document's methods throughout, as written, for "
                 "comparison (its calibration fits, its filter without motion compensation, its detector and "
                 "locator rules)")
      ->check(CLI::IsMember({"ours", "design-document"}));
}

offline::PipelineChoice pipeline_choice(const std::string& value) {
  return value == "design-document" ? offline::PipelineChoice::kDesignDocument : offline::PipelineChoice::kOurs;
}

offline::ReplayProgress progress_line(const std::filesystem::path& recording) {
  if (::isatty(STDERR_FILENO) != 1) return {};
  const std::string name = recording.filename().string();
  return [name, last = -1](uint64_t rows, double fraction) mutable {
    if (fraction >= 1.0) {
      std::fprintf(stderr, "\r%s: done (%llu frames)\n", name.c_str(), static_cast<unsigned long long>(rows));
      return;
    }
    const int p = std::min(99, static_cast<int>(100.0 * fraction));
    if (p == last) return;
    last = p;
    std::fprintf(stderr, "\r%s: %3d%% (%llu frames)", name.c_str(), p, static_cast<unsigned long long>(rows));
  };
}

can::ReferenceLog load_reference(const std::filesystem::path& can_log, const can::ReferenceLayout& layout,
                                 const char* command) {
  can::ReferenceLog log = can::load_reference_log(can_log, layout);
  if (log.lines_bad > 0)
    std::fprintf(stderr, "%s: warning: %s: %llu malformed lines skipped (the first: %s)\n", command, can_log.c_str(),
                 static_cast<unsigned long long>(log.lines_bad), log.first_bad_line.c_str());
  if (log.out_of_order > 0 || log.duplicates > 0)
    std::fprintf(stderr,
                 "%s: warning: %s: %llu reference samples out of time order (sorted), %llu at the time of another "
                 "(dropped)\n",
                 command, can_log.c_str(), static_cast<unsigned long long>(log.out_of_order),
                 static_cast<unsigned long long>(log.duplicates));
  return log;
}

void warn_dropped(const pipeline::PipelineStats& stats, const std::filesystem::path& recording, const char* command) {
  if (const auto what = offline::describe_dropped(stats, recording))
    std::fprintf(stderr, "%s: warning: %s\n", command, what->c_str());
}

}  // namespace boomsense::tool
