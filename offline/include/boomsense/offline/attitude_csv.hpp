// The CSV files of `boomsense attitude` (INTERFACES.md section 5), a file
// format beside the I/O-free filter (estimator/attitude):
// input header `t,gx,gy,gz,ax,ay,az` (s, rad/s, m/s^2), output `t,ux,uy,uz`.
#pragma once

#include "boomsense/attitude/dcm_ekf.hpp"

#include <cstdio>
#include <istream>
#include <string>
#include <vector>

namespace boomsense::offline {

using attitude::DcmEkf;
using attitude::State;
using attitude::Vector3;

struct ImuSample {
  double t_s = 0.0;
  Vector3 gyro_radps = Vector3::Zero();
  Vector3 accel_mps2 = Vector3::Zero();
};

struct ImuCsv {
  std::vector<ImuSample> samples;
  // The time field exactly as written, so the output repeats it digit for digit.
  std::vector<std::string> t_text;
};

// Reads the whole input. The header must name the seven columns (any order,
// other columns ignored); every row needs one field per header column, each a
// number (`nan` is a number: the filter rejects and counts that sample); t
// strictly increasing. Blank lines are skipped. Throws std::runtime_error
// "NAME:LINE: reason" on anything else.
ImuCsv read_imu_csv(std::istream& in, const std::string& name);
ImuCsv read_imu_csv_file(const std::string& path);

// Runs the filter over every sample and writes `t,ux,uy,uz` rows (header
// first) to out. Returns the filter's final state (its counters say how many
// samples were rejected or saturated).
State write_up_csv(const ImuCsv& input, DcmEkf& filter, std::FILE* out);

}  // namespace boomsense::offline
