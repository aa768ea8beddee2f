// A digital level's readings at a drive's rests (calib pose --levels,
// INTERFACES section 5): what the dataset's calibration drive and every
// programme session write as their levels.csv.
#pragma once

#include <cstdint>
#include <filesystem>
#include <utility>
#include <vector>

#include "boomsense/sim/params.hpp"
#include "boomsense/sim/scene.hpp"

namespace boomsense::sim {

// Rests of a programme: intervals of at least min_s over which no joint's
// track leaves the pose it started in by more than 0.02 deg (1 mm for the
// extension), in 10 ms steps; the hydraulics' ringing is not in the tracks.
std::vector<std::pair<double, double>> programme_rests(const Scene& scene, double duration_s, double min_s);

// What a level laid on segment 2 (the main boom, beside unit 4) or 3 (the
// outer boom's telescope, beside unit 3) reads at t: the segment's direction
// as the boom bends at that spot, against the horizontal pointing away from
// the slew axis, positive up; against gravity (the chassis' tilt in it) or,
// zeroed on the crane, against its column.
double level_reading_deg(const Scene& scene, const crane::Kinematics& kin, int segment, double t_s,
                         bool against_gravity);

// `time_s,segment,inclination_deg` at `count` (a number drawn from it) of
// the rests of 2 s or more, spread over the drive, both segments at each,
// read well inside the rest, with dataset.level_sigma_deg of error.
void write_level_readings(const std::filesystem::path& path, const Scene& scene, const crane::Kinematics& kin,
                          const DatasetParams& ds, const Range& count, uint64_t seed, double duration_s,
                          int64_t epoch_us, std::vector<std::filesystem::path>& files);

}  // namespace boomsense::sim
