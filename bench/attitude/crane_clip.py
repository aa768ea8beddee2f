#!/usr/bin/env python3
"""Saturation on crane strikes: `boomsense attitude` on each unit of a
recording (INTERFACES.md section 2), as recorded and clipped per axis at
+-CLIP_G g.

crane-dev's strikes stay below the MPU-6050's 8 g (its largest reading is
7.5 g), so the pipeline never sees a clipped sample there. This clips the
recorded accelerometer at a lower level to make its strikes saturate, and
compares, per unit, the up vector of

- the filter told CLIP_G (the saturation model), and
- the filter told 16 g (it takes the clipped samples at face value)

with the up vector of the unclipped recording (the reference: the truth of
each unit's up is not in the recording). Prints RMS and largest angle (deg)
over the whole session, for units with at least one clipped sample.

Usage: crane_clip.py --bin BUILD/bin REC.tsv CLIP_G
(numpy needed: run it with build/venv-bench/bin/python)
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

G_MPS2 = 9.81          # INTERFACES.md section 1
ACCEL_LSB_PER_G = 4096.0
GYRO_LSB_PER_DPS = 65.5


def run_attitude(binary, csv, accel_range_g):
    res = subprocess.run([binary, "attitude", "--accel-range-g", f"{accel_range_g:g}", csv],
                         capture_output=True, text=True, check=True)
    return np.loadtxt(res.stdout.splitlines()[1:], delimiter=",")[:, 1:4]


def angle_deg(est, ref):
    c = np.sum(est * ref, axis=1) / (np.linalg.norm(est, axis=1) * np.linalg.norm(ref, axis=1))
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="folder holding boomsense")
    ap.add_argument("recording")
    ap.add_argument("clip_g", type=float)
    args = ap.parse_args()
    binary = os.path.join(args.bin, "boomsense")
    try:
        cols = np.loadtxt(args.recording, comments="#", usecols=(0, 1, 2, 3, 4, 5, 7, 12), dtype=np.int64, ndmin=2)
    except (OSError, ValueError) as e:
        sys.exit(f"crane_clip: error: {args.recording}: {e}")
    lim = args.clip_g * G_MPS2
    with tempfile.TemporaryDirectory(prefix="crane_clip_") as tmp:
        for serial in sorted(set(cols[:, 6].tolist())):
            u = cols[cols[:, 6] == serial]
            # time from the unit's microsecond counter (wraps at 2^32)
            t = np.concatenate([[0.0], np.cumsum(np.mod(np.diff(u[:, 7]), 2 ** 32))]) * 1e-6
            keep = np.concatenate([[True], np.diff(t) > 0])
            u, t = u[keep], t[keep]
            acc = u[:, 0:3] / ACCEL_LSB_PER_G * G_MPS2
            gyr = np.radians(u[:, 3:6] / GYRO_LSB_PER_DPS)
            n_clipped = int(np.sum(np.any(np.abs(acc) >= 0.98 * lim, axis=1)))
            if n_clipped == 0:
                continue
            raw_csv = os.path.join(tmp, f"{serial}.csv")
            clip_csv = os.path.join(tmp, f"{serial}_clipped.csv")
            header = "t,gx,gy,gz,ax,ay,az"
            np.savetxt(raw_csv, np.column_stack([t, gyr, acc]), delimiter=",", fmt="%.9g", header=header, comments="")
            np.savetxt(clip_csv, np.column_stack([t, gyr, np.clip(acc, -lim, lim)]), delimiter=",", fmt="%.9g",
                       header=header, comments="")
            ref = run_attitude(binary, raw_csv, 16.0)
            told = angle_deg(run_attitude(binary, clip_csv, args.clip_g), ref)
            wide = angle_deg(run_attitude(binary, clip_csv, 16.0), ref)
            print(f"unit {serial}: {len(t)} samples, {n_clipped} clipped at {args.clip_g:g} g | "
                  f"told {args.clip_g:g} g: rms {np.sqrt(np.mean(told ** 2)):.4f} max {told.max():.3f} | "
                  f"told 16 g: rms {np.sqrt(np.mean(wide ** 2)):.4f} max {wide.max():.3f}", flush=True)


if __name__ == "__main__":
    main()
