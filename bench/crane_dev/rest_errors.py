#!/usr/bin/env python3
"""Joint-angle errors at the rests of one or more drives, and what explains
them (issue 22: is a bias a function of the pose, or of the session?).

    rest_errors.py NAME:ANGLES.csv:TRUTH.csv [NAME:ANGLES.csv:TRUTH.csv ...]

ANGLES.csv is `replay --angles` output (time_s,q2_deg,q3_deg), TRUTH.csv the
drive's truth (time_s,q1,q2,q3,q4 in rad and m, crane-dev's
motion/*_truth.csv). A rest: every joint still (|rate| below 0.2 deg/s slew,
0.05 deg/s lift and transfer, 2 mm/s extension) for more than 1 s; its error
is the mean over its last 70 % (the first 30 % holds the stop's swing).

Prints each rest (time, pose, errors of q2, of the outer boom's absolute
angle q2 + q3 and of q3), then least-squares fits of the rests' errors over
all drives given: a constant, one constant per drive (a session shift), the
outer boom's attitude (sin/cos of 2 theta: what an accelerometer's scale and
cross-axis errors give) and both. Residual RMS per fit, in degrees.

Standard library and numpy. Not a ctest test: a diagnostic for
docs/pose.md ("What falls short")."""

import sys

import numpy as np

STILL = {"q1": 0.2, "q2": 0.05, "q3": 0.05}  # deg/s
STILL_Q4 = 0.002  # m/s


def fail(msg):
    print(f"rest_errors: error: {msg}", file=sys.stderr)
    sys.exit(1)


def read(path, cols):
    try:
        data = np.genfromtxt(path, delimiter=",", names=True)
    except OSError as e:
        fail(f"{path}: {e.strerror or e}")
    if data.dtype.names is None or any(c not in data.dtype.names for c in cols):
        fail(f"{path}: needs the columns {','.join(cols)}")
    if data.size < 2:
        fail(f"{path}: fewer than two rows")
    return data


def rests(angles_path, truth_path):
    a = read(angles_path, ["time_s", "q2_deg", "q3_deg"])
    t = read(truth_path, ["time_s", "q1", "q2", "q3", "q4"])
    ts = a["time_s"]
    if ts[0] < t["time_s"][0] or ts[-1] > t["time_s"][-1]:
        fail(f"{angles_path}: times {ts[0]:.3f}..{ts[-1]:.3f} lie outside {truth_path}'s")
    q = {k: np.interp(ts, t["time_s"], t[k]) for k in ("q1", "q2", "q3", "q4")}
    for k in ("q1", "q2", "q3"):
        q[k] = np.degrees(q[k])
    moving = np.abs(np.gradient(q["q4"], ts)) > STILL_Q4
    for k, lim in STILL.items():
        moving |= np.abs(np.gradient(q[k], ts)) > lim
    e2 = a["q2_deg"] - q["q2"]
    e3 = a["q3_deg"] - q["q3"]
    out = []
    i = 0
    while i < len(ts):
        if moving[i]:
            i += 1
            continue
        j = i
        while j < len(ts) and not moving[j]:
            j += 1
        if ts[j - 1] - ts[i] > 1.0:
            s = slice(i + int(0.3 * (j - i)), j)
            out.append([ts[i] - ts[0], q["q1"][s].mean(), q["q2"][s].mean(), q["q3"][s].mean(), q["q4"][s].mean(),
                        e2[s].mean(), e3[s].mean()])
        i = j
    return np.array(out)


def fits(errors, drive, theta):
    ones = np.ones(len(errors))
    dummies = np.column_stack([drive == k for k in np.unique(drive)]).astype(float)
    attitude = np.column_stack([np.sin(2 * theta), np.cos(2 * theta)])
    for name, x in [("constant", ones[:, None]), ("one constant per drive", dummies),
                    ("attitude (sin, cos 2 theta)", np.column_stack([ones, attitude])),
                    ("per drive + attitude", np.column_stack([dummies, attitude]))]:
        coef, *_ = np.linalg.lstsq(x, errors, rcond=None)
        r = errors - x @ coef
        print(f"    {name:<30} residual {np.sqrt(np.mean(r ** 2)):.3f}  coefficients {np.round(coef, 3).tolist()}")


def main(argv):
    if not argv or any(arg.count(":") != 2 for arg in argv):
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    all_rests, drive = [], []
    for k, arg in enumerate(argv):
        name, angles, truth = arg.split(":")
        r = rests(angles, truth)
        if len(r) == 0:
            fail(f"{angles}: no rest of more than 1 s")
        print(f"{name}: {len(r)} rests")
        for row in r:
            print(f"  t {row[0]:6.1f} s  q1 {row[1]:7.1f}  q2 {row[2]:5.1f}  q2+q3 {row[2] + row[3]:7.1f}  "
                  f"q4 {row[4]:.2f} m   error q2 {row[5]:+.3f}  q2+q3 {row[5] + row[6]:+.3f}  q3 {row[6]:+.3f}")
        all_rests.append(r)
        drive += [k] * len(r)
    r = np.vstack(all_rests)
    drive = np.array(drive)
    print("outer boom's absolute angle (q2 + q3) at the rests, fitted by:")
    fits(r[:, 5] + r[:, 6], drive, np.radians(r[:, 2] + r[:, 3]))
    print("lift q2 at the rests (the main boom's attitude), fitted by:")
    fits(r[:, 5], drive, np.radians(r[:, 2]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
