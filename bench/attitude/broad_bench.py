#!/usr/bin/env python3
"""BROAD inclination benchmark: `boomsense attitude` (both variants) beside VQF
(6D, default parameters) and a complementary filter, all in one run.

Metric (shared/broad/README.md): per trial, RMS of the angle between the
estimated and the true up vector over samples with moving == 1 and finite
truth; a set of trials is summarised by the plain mean of the per-trial RMSEs.

Speed: samples per second on one core of DcmEkf::update() (bench/attitude/
attitude_speed, input parsed beforehand) and of VQF's compiled core
(VQF.updateBatch, the loop runs in C++), on the same files in the same run.

Clipped run (--clip-accel-g G --clip-gyro-dps D): every input axis is clipped
at +-G * 9.81 m/s^2 and +-D deg/s, as an MPU-6050 at those ranges saturates,
and written to a temporary CSV. `boomsense attitude` runs on it told those
ranges (as its defaults are for the MPU-6050) and told the BROAD sensor's
own +-16 g / +-2000 deg/s (so it takes the clipped samples at face value);
VQF and the complementary filter get the clipped samples. No speed runs.

Usage: broad_bench.py --bin BUILD/bin --broad DIR [--markdown OUT.md]
                      [--clip-accel-g G --clip-gyro-dps D]
"""
import argparse
import glob
import io
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from vqf import VQF

# The BROAD IMU (myon aktos-t) has +-16 g and +-2000 deg/s; these are the
# ranges the clip detector is told about, not tuning.
SENSOR_OPTS = ["--gyro-range-dps", "2000", "--accel-range-g", "16"]
G_MPS2 = 9.81


def up_from_quat(q):
    """u = R(q)^T e_z for q = (w, x, y, z), sensor -> earth (README)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1)


def rmse_deg(est, truth, moving):
    ok = (moving == 1) & np.all(np.isfinite(truth), axis=1)
    e = est[ok] / np.linalg.norm(est[ok], axis=1, keepdims=True)
    t = truth[ok] / np.linalg.norm(truth[ok], axis=1, keepdims=True)
    ang = np.degrees(np.arccos(np.clip(np.sum(e * t, axis=1), -1.0, 1.0)))
    return float(np.sqrt(np.mean(ang ** 2)))


def complementary(t, gyr, acc, tau_s=1.0):
    """Baseline: rotate u with the gyroscope (du/dt = u x w), pull it towards
    the normalised accelerometer with time constant tau_s."""
    u = acc[0] / np.linalg.norm(acc[0])
    out = np.empty_like(acc)
    out[0] = u
    for i in range(1, len(t)):
        dt = t[i] - t[i - 1]
        u = u + dt * np.cross(u, gyr[i])
        a = acc[i]
        n = np.linalg.norm(a)
        if n > 0:
            k = dt / (tau_s + dt)
            u = u + k * (a / n - u)
        u = u / np.linalg.norm(u)
        out[i] = u
    return out


def run_boomsense(binary, variant, path, sensor_opts):
    res = subprocess.run([binary, "attitude", "--variant", variant, *sensor_opts, path],
                         check=True, capture_output=True, text=True)
    if res.stderr:
        sys.stderr.write(res.stderr)
    return np.loadtxt(io.StringIO(res.stdout), delimiter=",", skiprows=1)[:, 1:4]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="folder holding boomsense and attitude_speed")
    ap.add_argument("--broad", required=True)
    ap.add_argument("--markdown", help="write the result table here too")
    ap.add_argument("--speed-repeats", type=int, default=5)
    ap.add_argument("--clip-accel-g", type=float, help="clip the accelerometer at +-G g (per axis)")
    ap.add_argument("--clip-gyro-dps", type=float, help="clip the gyroscope at +-D deg/s (per axis)")
    args = ap.parse_args()
    clipping = args.clip_accel_g is not None or args.clip_gyro_dps is not None
    if clipping and (args.clip_accel_g is None or args.clip_gyro_dps is None):
        sys.exit("broad_bench: error: --clip-accel-g and --clip-gyro-dps go together")

    boomsense = os.path.join(args.bin, "boomsense")
    speed = os.path.join(args.bin, "attitude_speed")
    inputs = sorted(glob.glob(os.path.join(args.broad, "*_input.csv")))
    if not inputs:
        sys.exit(f"broad_bench: error: no *_input.csv in {args.broad}")

    if clipping:
        clip_opts = ["--gyro-range-dps", f"{args.clip_gyro_dps:g}", "--accel-range-g", f"{args.clip_accel_g:g}"]
        methods = ["improved", "improved_wide", "paper", "vqf", "complementary"]
        titles = [f"DCM improved, told {args.clip_accel_g:g} g / {args.clip_gyro_dps:g} deg/s",
                  "DCM improved, told 16 g / 2000 deg/s", "DCM paper", "VQF 6D", "complementary"]
        clipped_dir = tempfile.TemporaryDirectory(prefix="broad_clipped_")
    else:
        methods = ["improved", "paper", "vqf", "complementary"]
        titles = ["DCM improved", "DCM paper", "VQF 6D", "complementary"]
    rows = []
    clipped_samples = {}
    vqf_time_s = 0.0
    n_total = 0
    for path in inputs:
        trial = os.path.basename(path)[: -len("_input.csv")]
        inp = np.loadtxt(path, delimiter=",", skiprows=1)
        tru = np.loadtxt(path.replace("_input.csv", "_truth.csv"), delimiter=",", skiprows=1)
        t, gyr, acc = inp[:, 0], np.ascontiguousarray(inp[:, 1:4]), np.ascontiguousarray(inp[:, 4:7])
        truth, moving = tru[:, 1:4], tru[:, 4]
        est = {}
        if clipping:
            a_max = args.clip_accel_g * G_MPS2
            w_max = np.radians(args.clip_gyro_dps)
            clipped_samples[trial] = (int(np.sum(np.any(np.abs(acc) > a_max, axis=1))),
                                      int(np.sum(np.any(np.abs(gyr) > w_max, axis=1))))
            acc = np.ascontiguousarray(np.clip(acc, -a_max, a_max))
            gyr = np.ascontiguousarray(np.clip(gyr, -w_max, w_max))
            path = os.path.join(clipped_dir.name, os.path.basename(path))
            np.savetxt(path, np.column_stack([t, gyr, acc]), delimiter=",", fmt="%.9g",
                       header="t,gx,gy,gz,ax,ay,az", comments="")
            est["improved"] = run_boomsense(boomsense, "improved", path, clip_opts)
            est["improved_wide"] = run_boomsense(boomsense, "improved", path, SENSOR_OPTS)
            est["paper"] = run_boomsense(boomsense, "paper", path, clip_opts)
        else:
            est["improved"] = run_boomsense(boomsense, "improved", path, SENSOR_OPTS)
            est["paper"] = run_boomsense(boomsense, "paper", path, SENSOR_OPTS)
        ts = float(np.median(np.diff(t)))
        best = 1e300
        for _ in range(1 if clipping else args.speed_repeats):
            f = VQF(ts)
            start = time.perf_counter()
            out = f.updateBatch(gyr, acc)
            best = min(best, time.perf_counter() - start)
        vqf_time_s += best
        n_total += len(t)
        est["vqf"] = up_from_quat(out["quat6D"])
        est["complementary"] = complementary(t, gyr, acc)
        rows.append((trial, {m: rmse_deg(est[m], truth, moving) for m in methods}))
        print(trial, " ".join(f"{m}={rows[-1][1][m]:.3f}" for m in methods), flush=True)

    out = io.StringIO()
    if clipping:
        out.write(f"Inputs clipped per axis at +-{args.clip_accel_g:g} g (g = {G_MPS2} m/s^2) and "
                  f"+-{args.clip_gyro_dps:g} deg/s.\n\n")
        out.write("| trial | samples beyond the range (accel / gyro) | " + " | ".join(titles) + " |\n")
        out.write("|---|---|" + "---|" * len(methods) + "\n")
        for trial, r in rows:
            na, ng = clipped_samples[trial]
            out.write(f"| {trial} | {na} / {ng} | " + " | ".join(f"{r[m]:.2f}" for m in methods) + " |\n")
        means = {m: float(np.mean([r[m] for _, r in rows])) for m in methods}
        out.write("| **mean** | | " + " | ".join(f"**{means[m]:.3f}**" for m in methods) + " |\n")
        clipped_dir.cleanup()
        print()
        print(out.getvalue())
        if args.markdown:
            with open(args.markdown, "w") as fh:
                fh.write(out.getvalue())
        return

    speeds = {}
    for variant in ("improved", "paper"):
        res = subprocess.run([speed, variant, str(args.speed_repeats), *inputs], check=True, capture_output=True,
                             text=True)
        n = 0
        secs = 0.0
        for line in res.stdout.split("\n"):
            if line.strip():
                parts = line.split()
                n += int(parts[1])
                secs += float(parts[2])
        speeds[variant] = n / secs
    speeds["vqf"] = n_total / vqf_time_s

    out.write("| trial | " + " | ".join(titles) + " |\n|---|" + "---|" * len(methods) + "\n")
    for trial, r in rows:
        out.write(f"| {trial} | " + " | ".join(f"{r[m]:.2f}" for m in methods) + " |\n")
    means = {m: float(np.mean([r[m] for _, r in rows])) for m in methods}
    out.write("| **mean** | " + " | ".join(f"**{means[m]:.3f}**" for m in methods) + " |\n\n")
    out.write(f"Speed, samples/s on one core ({n_total} samples, best of {args.speed_repeats}): "
              f"DCM improved {speeds['improved']:.3g}, DCM paper {speeds['paper']:.3g}, "
              f"VQF C++ core {speeds['vqf']:.3g}.\n")
    print()
    print(out.getvalue())
    if args.markdown:
        with open(args.markdown, "w") as fh:
            fh.write(out.getvalue())


if __name__ == "__main__":
    main()
