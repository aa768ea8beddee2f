#!/usr/bin/env python3
"""What the channels beyond the cabin cost the live client (issue 15): 6
units at 1 kHz, the full estimator with the page and the CAN reference
(bench_live.py's "full" run), without and with MQTT at 20 Hz (a real
mosquitto on loopback, a mosquitto_sub reading everything) and the CAN pose
output at 100 Hz (candump stream). The two configurations alternate, PAIRS
times, so that the shared machine's load drifts into both alike; reported:
the median client CPU and frame->angle p99 of each, and their ratio (goal:
within 10 %).

    bench/live/bench_egress.py BINDIR [--seconds S] [--pairs N]

Input check: every run must be complete (bench_live's rule: 6 units, no
frame dropped by the simulator, >= 99.5 % of the units' frames recorded),
and with the channels on, the subscriber must have received >= 90 % of
the pose messages and the CAN stream >= 90 % of the frames the rates
promise; otherwise no figure is printed. Figures: docs/performance.md."""

import argparse
import getpass
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import bench_live  # noqa: E402
from harness import free_port_pair  # noqa: E402


def complete(r, min_share=0.995):
    share = r["rows_in_file"] / r["expected"] if r["expected"] else 0.0
    return r["units_seen"] == 6 and r["sim_dropped"] == 0 and share >= min_share, share


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bindir")
    ap.add_argument("--seconds", type=float, default=30)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--calib", default=os.path.join(bench_live.ROOT, "test", "live", "data", "calib"))
    ap.add_argument("--crane", default=os.path.join(bench_live.ROOT, "config", "crane.toml"))
    a = ap.parse_args()
    if not shutil.which("mosquitto") or not shutil.which("mosquitto_sub"):
        sys.exit("bench_egress: mosquitto and mosquitto_sub are needed (Debian mosquitto, mosquitto-clients)")
    tmp = tempfile.mkdtemp(prefix="boomsense-bench-egress-")
    port = free_port_pair() + 1
    conf = os.path.join(tmp, "mosquitto.conf")
    with open(conf, "w") as f:
        f.write(f"user {getpass.getuser()}\nlistener {port} 127.0.0.1\nallow_anonymous true\n")
    broker = subprocess.Popen(["mosquitto", "-c", conf], stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    print(f"load average before: {os.getloadavg()[0]:.2f} (cores: {os.cpu_count()})")
    results = {"off": [], "on": []}
    try:
        for i in range(a.pairs):
            for mode in ("off", "on"):
                extra, sub, sub_out, can_out = [], None, None, None
                if mode == "on":
                    sub_out = os.path.join(tmp, f"sub{i}.txt")
                    sub = subprocess.Popen(["mosquitto_sub", "-h", "127.0.0.1", "-p", str(port), "-t",
                                            "boomsense/bench/pose", "-F", "%U"], stdout=open(sub_out, "wb"))
                    can_out = os.path.join(tmp, f"can{i}.log")
                    extra = ["--mqtt", f"mqtt://127.0.0.1:{port}", "--crane-id", "bench", "--mqtt-hz", "20",
                             "--can-out-log", can_out, "--can-out-hz", "100"]
                r = bench_live.run(a.bindir, a.seconds, True, a.calib, a.crane, extra_args=extra)
                ok, share = complete(r)
                if not ok:
                    sys.exit(f"bench_egress: run {i + 1} ({mode}): input incomplete ({r['units_seen']} units, "
                             f"{100 * share:.2f} % recorded, {r['sim_dropped']} dropped by the simulator); "
                             "no figure is reported")
                if mode == "on":
                    sub.terminate()
                    sub.wait()
                    # The client ran warm-up + measured time; the rates hold over all of it.
                    stamps = [float(x) for x in open(sub_out).read().split()]
                    frames = sum(1 for ln in open(can_out) if "#" in ln and "18EEFF" not in ln)
                    run_s = r["measured_s"] + 3.0
                    r["pose_share"] = len(stamps) / (20 * run_s)
                    r["can_share"] = frames / (100 * run_s)
                    if r["pose_share"] < 0.9 or r["can_share"] < 0.9:
                        sys.exit(f"bench_egress: run {i + 1}: only {100 * r['pose_share']:.0f} % of the pose "
                                 f"messages and {100 * r['can_share']:.0f} % of the CAN frames arrived; "
                                 "no figure is reported")
                print(f"run {i + 1} {mode:>3}: client CPU {r['cpu_pct']:5.2f} %, p99 {r.get('p99', float('nan')):.3f} ms"
                      + (f", MQTT pose {100 * r['pose_share']:.0f} %, CAN {100 * r['can_share']:.0f} % of the rate"
                         if mode == "on" else ""), flush=True)
                results[mode].append(r)
    finally:
        broker.terminate()
        broker.wait()
        shutil.rmtree(tmp, ignore_errors=True)
    med = {m: (statistics.median(x["cpu_pct"] for x in rs), statistics.median(x["p99"] for x in rs))
           for m, rs in results.items()}
    print(f"without MQTT/CAN out: client CPU {med['off'][0]:.2f} % of one core, p99 {med['off'][1]:.3f} ms "
          f"(medians of {a.pairs})")
    print(f"with MQTT 20 Hz + CAN 100 Hz: client CPU {med['on'][0]:.2f} %, p99 {med['on'][1]:.3f} ms")
    print(f"ratio: CPU {med['on'][0] / med['off'][0]:.3f}, p99 {med['on'][1] / med['off'][1]:.3f} (goal <= 1.10)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
