// The crane's joint state (DH variables of Table 1 and the tool's free
// joints), without the kinematics: what the CAN reference carries, what the
// estimator believes. No Eigen, so wire-format code can use it.
#pragma once

namespace boomsense::crane {

// Joint state of the crane. q1..q4 are the DH variables of Table 1 (q4 is the
// whole d4, not the telescope's stroke). The tool is not in the tables: it
// hangs from the tip on a two-axis free pivot (sway) and turns about its pole
// (rotator, measured relative to the slew).
struct JointState {
  double q1_rad = 0.0;      // slew (theta1)
  double q2_rad = 0.0;      // lift (theta2)
  double q3_rad = 0.0;      // transfer (theta3)
  double q4_m = 2.0;        // extension (d4)
  double q5_rad = 0.0;      // tool rotator, about the pole, relative to q1
  double sway_x_rad = 0.0;  // tool pole about the base x axis (+ moves unit 1 to +y)
  double sway_y_rad = 0.0;  // tool pole about the base y axis (+ moves unit 1 to -x)
};

}  // namespace boomsense::crane
