// The comma-separated files of the offline tool, read by column name with
// CsvTable (errors "PATH:LINE: what"):
//   A.csv    time_s,q2_deg,q3_deg                                  (replay --angles)
//   E.csv    time_s,primary_unit,span,position,magnitude_ms2       (replay --impacts)
//   REF.csv  time_s,span,position                                  (the strikes' reference, INTERFACES 5)
//   the simulator's impacts_truth.csv (time_s,kind,...) and labels.csv (time_s,motion).
// The one reader of each: `calib impacts` and `report` read REF.csv here alike.
#pragma once

#include <filesystem>
#include <vector>

#include "boomsense/report/evaluation.hpp"

namespace boomsense::offline {

// Rows in file order; time_s must not go backwards; at least one row.
std::vector<report::AngleSample> read_angles_csv(const std::filesystem::path& path);
// Sorted by time (stable).
std::vector<report::ImpactEvent> read_impacts_csv(const std::filesystem::path& path);
// In file order, each with its line number; span 1..5, position 0..1. May be empty.
std::vector<report::ReferenceStrike> read_strikes_csv(const std::filesystem::path& path);
std::vector<report::TrueImpact> read_impact_truth_csv(const std::filesystem::path& path);
std::vector<report::Label> read_labels_csv(const std::filesystem::path& path);

}  // namespace boomsense::offline
