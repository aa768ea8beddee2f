#!/usr/bin/env python3
"""calib pose --levels on a fleet crane whose accelerometer refinement is
kept: the slews' error must not change sign with the slew's direction.

Why (docs/pose.md, "Without an ECU", step 2): the accelerometer's refinement
turns its frame by a few mrad; a gyro aligned to the unrefined accelerometer
then makes the attitude filter lag by rate x time constant x angle in every
slew, one sign per direction. Refined again against the refined
accelerometer, the error's odd part in the slew rate shrinks. On this
fixture (fleet simulator, hardware seed 24): without that second refinement
the odd part was 0.111 deg (lift) and 0.064 (transfer) per 10 deg/s, with
it 0.066 and 0.021 (root sum square 0.070). The clamps' offsets across the
boom did the rest (docs/pose.md, "What limited the fast slews"): with the
lever arms' third component 0.014 and -0.001 (0.014). The test holds the
root sum square under 0.035, which neither older build met.

    levels_slew_test.py BOOMSENSE CONFIG_DIR
"""

import json
import os
import subprocess
import sys
import tempfile

import numpy as np


def fail(why):
    print(f"levels_slew_test: FAIL: {why}", file=sys.stderr)
    sys.exit(1)


def run(*cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"{' '.join(cmd[:3])} exited {p.returncode}: {p.stderr.strip()[-400:]}")
    return p.stdout


def slew_odd_part(angles_csv, truth_csv):
    """Per constant-rate slew (boom otherwise still) the mean error; fitted
    as c0 + c1 r + c2 r^2 in r = rate / 10 deg/s; returns (rates, c1 lift, c1 transfer)."""
    a = np.genfromtxt(angles_csv, delimiter=",", names=True)
    t = np.genfromtxt(truth_csv, delimiter=",", names=True)
    ts = a["time_s"]
    q1 = np.interp(ts, t["time_s"], np.unwrap(t["q1"]))
    q2 = np.degrees(np.interp(ts, t["time_s"], t["q2"]))
    q3 = np.degrees(np.interp(ts, t["time_s"], t["q3"]))
    rate = np.degrees(np.gradient(q1, ts))
    steady = (np.abs(rate) > 4) & (np.abs(np.gradient(rate, ts)) < 2) & \
        (np.abs(np.gradient(q2, ts)) < 0.2) & (np.abs(np.gradient(q3, ts)) < 0.2)
    idx = np.where(steady)[0]
    slews = [s for s in np.split(idx, np.where(np.diff(idx) > 1)[0] + 1) if len(s) >= 100]
    r = np.array([rate[s].mean() for s in slews]) / 10.0
    e2 = np.array([(a["q2_deg"] - q2)[s].mean() for s in slews])
    e3 = np.array([(a["q3_deg"] - q3)[s].mean() for s in slews])
    if len(slews) < 4 or (r > 0).sum() < 2 or (r < 0).sum() < 2:
        fail(f"the fixture's evaluation drive has {len(slews)} constant slews, rates {np.round(r * 10)} deg/s: "
             "4 or more, 2 or more in each direction, needed")
    design = np.vstack([np.ones_like(r), r, r * r]).T
    c2 = np.linalg.lstsq(design, e2, rcond=None)[0]
    c3 = np.linalg.lstsq(design, e3, rcond=None)[0]
    return r * 10, c2[1], c3[1]


def main():
    if len(sys.argv) != 3:
        fail("usage: levels_slew_test.py BOOMSENSE CONFIG_DIR")
    boomsense, config = sys.argv[1], os.path.abspath(sys.argv[2])
    with tempfile.TemporaryDirectory(prefix="levels_slew_") as work:
        sim_toml = os.path.join(work, "fleet_small.toml")
        with open(sim_toml, "w") as f:
            # config/sim-fleet.toml's fleet, with short sessions.
            f.write(f"""version = 1
crane_config = "{config}/crane.toml"
[imu]
cross_axis_sigma = 0.01
[mounting]
position_sigma_m = 0.06
[motion]
constant_slew_degps = [8, 40]
[dataset]
level_against_gravity = 0
pose_s = 12
cal_drive_s = 120
eval_drive_s = 90
level_rests = [6, 6]
[impacts]
series = 1
strikes_per_span = 1
baits_per_series = 1
""")
        ds, calib = os.path.join(work, "ds"), os.path.join(work, "calib")
        run(boomsense, "sim", "--config", sim_toml, "--programme", "dataset", "--seed", "124", "--hardware-seed", "24",
            "--out", ds)
        poses = sorted(os.path.join(ds, "calib", p) for p in os.listdir(os.path.join(ds, "calib")))
        run(boomsense, "calib", "imu", "--calib", calib, *poses)
        report = run(boomsense, "calib", "pose", "--config", os.path.join(ds, "crane.toml"), "--calib", calib,
                     "--levels", os.path.join(ds, "motion", "cal_levels.csv"), os.path.join(ds, "motion", "cal.tsv"))
        with open(os.path.join(calib, "pose.json")) as f:
            pose = json.load(f)
        units = pose.get("units", {})
        refined = [u for u, v in units.items() if "accel_correction" in v]
        if not refined:
            fail("no accelerometer refined on this fixture any more: it no longer tests what it is for "
                 "(choose a hardware seed whose calib pose --levels keeps one)")
        for u in refined:
            # Refined once more, reported once, and in pose.json.
            lines = [l for l in report.splitlines() if l.startswith(f"calib pose: unit {u} gyro: ")]
            if len(lines) != 1 or not lines[0].endswith("refined"):
                fail(f"unit {u}: calib pose reports its gyro {len(lines)} times, not once as refined: {lines}")
            if "gyro_correction" not in units[u]:
                fail(f"unit {u}: pose.json has no gyro_correction")
        angles = os.path.join(work, "angles.csv")
        run(boomsense, "replay", "--config", os.path.join(ds, "crane.toml"), "--calib", calib, "--angles", angles,
            os.path.join(ds, "motion", "eval.tsv"))
        rates, odd2, odd3 = slew_odd_part(angles, os.path.join(ds, "motion", "eval_truth.csv"))
        odd = float(np.hypot(odd2, odd3))
        print(f"levels_slew_test: accelerometers refined: units {', '.join(refined)}; slews at "
              f"{', '.join(f'{x:.0f}' for x in rates)} deg/s; odd part of the error: lift {odd2:+.3f}, transfer "
              f"{odd3:+.3f} deg per 10 deg/s (root sum square {odd:.3f}, limit 0.035)")
        if odd >= 0.035:
            fail(f"the slews' error changes with the slew's direction by {odd:.3f} deg per 10 deg/s (>= 0.035; "
                 f"lift {odd2:+.3f}, transfer {odd3:+.3f}): the gyros disagree with the refined accelerometers, "
                 f"or a clamp's offset across the boom is not fitted")
    print("levels_slew_test: PASS")


if __name__ == "__main__":
    main()
