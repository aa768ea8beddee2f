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

}  // namespace boomsense::tool
