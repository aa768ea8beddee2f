#!/usr/bin/python3
"""What the gyros' calibration leaves, against a simulated crane's truth (issue 23).

    true_gyros.py --data CRANE_DIR --calib CALIB_DIR [--out NEW_CALIB_DIR]

CRANE_DIR is a `boomsense sim --programme dataset` directory (its
hardware_truth.json holds each unit's accelerometer and gyro gain matrices);
CALIB_DIR what calib imu and calib pose made of it (crane_eval.py --work
DIR keeps it as DIR/calib). Prints, per angle unit, how far its corrected
gyro's axes are from its calibrated accelerometer's (mrad; the rotation part
of C_gyro G_gyro (C_accel G_accel)^-1 - I, and all of it as a norm): the
misalignment that turns a slew into a false tilt in the attitude filter.

--out copies CALIB_DIR there with each angle unit's gyro correction replaced
by the true one (the accelerometer as calibrated, the gyro aligned to it
exactly), its joint and slew axes turned with it: `boomsense replay` on it
shows what a perfect gyro refinement would leave. Never writes into CALIB_DIR.
Diagnosis only: no command of boomsense reads the truth.
"""
import argparse
import json
import pathlib
import shutil
import sys
import tomllib

import numpy as np


def fail(msg):
    print(f"true_gyros.py: {msg}", file=sys.stderr)
    sys.exit(2)


def accel_map(imu, pose_unit, true_gain):
    """The calibrated accelerometer's map from the true specific force (mid-range temperature)."""
    cx = imu["accel_cross"]
    cross = np.array([[1, cx[0], cx[1]], [0, 1, cx[2]], [0, 0, 1]])
    knot = imu["knots"][len(imu["knots"]) // 2]
    m = cross @ np.diag(1 / np.array(knot["accel_gain"])) @ true_gain
    refined = pose_unit.get("accel_correction")  # calib pose's a' = K a - d: K turns the frame
    if refined is not None:
        m = np.array(refined["K"]) @ m
    return m


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, type=pathlib.Path)
    ap.add_argument("--calib", required=True, type=pathlib.Path)
    ap.add_argument("--out", type=pathlib.Path)
    a = ap.parse_args()
    try:
        truth = json.loads((a.data / "hardware_truth.json").read_text())["units"]
        serials = tomllib.loads((a.data / "crane.toml").read_text())["units"]
        pose = json.loads((a.calib / "pose.json").read_text())
    except (OSError, KeyError, ValueError) as e:
        fail(f"cannot read the inputs: {e}")
    if "gyro_gain" not in truth.get("2", {}):
        fail(f"{a.data / 'hardware_truth.json'}: no gyro_gain (a dataset from before the gyro's truth was written)")
    if a.out and a.out.resolve() == a.calib.resolve():
        fail("--out must not be --calib")
    print("unit  rotation part (mrad)          |E| before -> after calib pose")
    for k in ("2", "3", "4", "5"):
        imu_path = a.calib / f"imu-{serials[k]}.json"
        try:
            imu = json.loads(imu_path.read_text())
        except (OSError, ValueError) as e:
            fail(f"{imu_path}: {e}")
        unit = pose["units"].get(k, {})
        ma = accel_map(imu, unit, np.array(truth[k]["accel_gain"]))
        gyro = np.array(truth[k]["gyro_gain"])
        corr = np.array(unit["gyro_correction"]) if "gyro_correction" in unit else np.eye(3)
        raw = gyro @ np.linalg.inv(ma) - np.eye(3)
        err = corr @ gyro @ np.linalg.inv(ma) - np.eye(3)
        rot = 0.5 * np.array([err[2, 1] - err[1, 2], err[0, 2] - err[2, 0], err[1, 0] - err[0, 1]]) * 1e3
        print(f"{k:>4}  [{rot[0]:+6.2f} {rot[1]:+6.2f} {rot[2]:+6.2f}]    "
              f"{np.linalg.norm(raw):.4f} -> {np.linalg.norm(err):.4f}")
        if a.out:
            ideal = ma @ np.linalg.inv(gyro)
            turn = ideal @ np.linalg.inv(corr)
            for axis in ("slew_axis", "joint_axis"):
                if axis in unit:
                    v = turn @ np.array(unit[axis])
                    unit[axis] = list(v / np.linalg.norm(v))
            unit["gyro_correction"] = ideal.tolist()
            pose["units"][k] = unit
    if a.out:
        if a.out.exists():
            fail(f"{a.out}: exists (not overwritten)")
        shutil.copytree(a.calib, a.out)
        (a.out / "pose.json").write_text(json.dumps(pose, indent=2) + "\n")
        print(f"the true gyros -> {a.out}")


if __name__ == "__main__":
    main()
