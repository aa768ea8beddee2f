#!/usr/bin/env python3
"""Soak benchmark (issue 14, item 7): the live chain of bench/live/bench_live.py
(`boomsense sim --live`: the simulated crane at real time, 6 units x 1 kHz on
ptys -> a boomsense-server per unit -> boomsense-client recording, with the
online estimator, the page server and the CAN reference) for --seconds
(default one hour).

    bench/soak/soak.py BINDIR --out DIR [--seconds 3600] [--interval-s 10]

Every --interval-s it samples, for the client, the simulator and each server:
RSS (VmRSS of /proc/PID/status), open file descriptors (/proc/PID/fd) and CPU
(utime+stime of /proc/PID/stat over the interval); the machine's load
average; and it fetches the page (/) and its JSON snapshot (/state) while one
SSE reader follows /events for the whole run. Samples go to DIR/samples.csv as
they are taken; the report goes to stdout and DIR/report.txt.

Input check (bench_live.stop_chain): the frames the simulator dropped (pty
full), the recording's rows per unit against the frames its 1 kHz counter
says it sent between its first and last row, the client's own "lost". No
RSS/fd/CPU figure is reported from a run that lost a frame (or a process that
died, or a page fetch that failed): the report then gives the shortfall and
exits 1.

Not a ctest test: figures go to docs/performance.md (## Soak)."""

import argparse
import csv
import getpass
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "bench", "live"))
sys.path.insert(0, os.path.join(ROOT, "test", "integration"))
from bench_live import cpu_s, page_port, sse_reader, start_chain, stop_chain  # noqa: E402
from harness import free_port_pair, stop_processes  # noqa: E402

WINDOW_S = 600.0  # CPU is reported per 10-minute window


def rss_kB(pid):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError(f"/proc/{pid}/status: no VmRSS")


def fd_count(pid):
    return len(os.listdir(f"/proc/{pid}/fd"))


def fetch(port, path):
    """(HTTP status, body bytes) of GET path on the page server; (0, 0) on error."""
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=5.0) as r:
            return r.status, len(r.read())
    except OSError:
        return 0, 0


def slope_per_h(ts, ys):
    """Least-squares slope dy/dt of the samples, per hour."""
    n = len(ts)
    if n < 2:
        return float("nan")
    mt, my = sum(ts) / n, sum(ys) / n
    stt = sum((t - mt) ** 2 for t in ts)
    return 3600.0 * sum((t - mt) * (y - my) for t, y in zip(ts, ys)) / stt if stt > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bindir")
    ap.add_argument("--out", required=True, help="directory for samples.csv and report.txt")
    ap.add_argument("--seconds", type=float, default=3600.0)
    ap.add_argument("--interval-s", type=float, default=10.0)
    ap.add_argument("--calib", default=os.path.join(ROOT, "test", "live", "data", "calib"))
    ap.add_argument("--crane", default=os.path.join(ROOT, "config", "crane.toml"))
    ap.add_argument("--workdir", help="scratch directory for the recording (default: a new one in $TMPDIR)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch directory (recording, logs)")
    ap.add_argument("--fifo-inputs", action="store_true",
                    help="simulator and servers under chrt -f 10 (needs root): on a shared, overloaded machine "
                         "a starved server lets the simulator's pty fill, which drops frames before the chain")
    ap.add_argument("--egress", action="store_true",
                    help="also MQTT at 20 Hz to a local mosquitto (a mosquitto_sub counts the pose messages) and "
                         "the CAN pose output at 100 Hz to a candump file (issue 15's channels)")
    a = ap.parse_args()
    if not (a.seconds > 0 and a.interval_s > 0 and a.seconds >= 2 * a.interval_s):
        ap.error("--seconds and --interval-s must be > 0, --seconds >= 2 x --interval-s")
    os.makedirs(a.out, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="boomsense-soak-", dir=a.workdir)
    procs = []
    report_lines = []

    def say(text):
        print(text, flush=True)
        report_lines.append(text)

    say(f"soak: {a.seconds:.0f} s, sample every {a.interval_s:.0f} s, bindir {a.bindir}, scratch {tmp}"
        f"{', simulator and servers SCHED_FIFO' if a.fifo_inputs else ''}")
    say(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} (cores: {os.cpu_count()})")
    egress_procs = []
    extra = []
    if a.egress:
        mqtt_port = free_port_pair() + 1
        conf = os.path.join(tmp, "mosquitto.conf")
        with open(conf, "w") as f:
            f.write(f"user {getpass.getuser()}\nlistener {mqtt_port} 127.0.0.1\nallow_anonymous true\n")
        egress_procs.append(subprocess.Popen(["mosquitto", "-c", conf], stderr=subprocess.DEVNULL))
        time.sleep(0.5)
        egress_procs.append(subprocess.Popen(["mosquitto_sub", "-p", str(mqtt_port), "-t", "boomsense/soak/pose",
                                              "-F", "%U"], stdout=open(os.path.join(tmp, "pose.txt"), "wb")))
        extra = ["--mqtt", f"mqtt://127.0.0.1:{mqtt_port}", "--crane-id", "soak", "--can-out-log",
                 os.path.join(tmp, "pose-can.log")]
        say("egress: MQTT pose 20 Hz to a local mosquitto, CAN pose 100 Hz to a candump file")
    try:
        procs, client, log_path = start_chain(a.bindir, tmp, True, a.calib, a.crane, fifo_inputs=a.fifo_inputs,
                                              extra_args=extra)
        time.sleep(3.0)  # warm-up: servers connected, estimator converged
        port = page_port(log_path)
        watched = [("client", client), ("sim", procs[0])] + [(f"server{i}", procs[i]) for i in range(1, 7)]
        stop = threading.Event()
        events = [0]
        reader = threading.Thread(target=sse_reader, args=(port, stop, events), daemon=True)
        reader.start()
        columns = ["t_s", "load1", "load5", "page_status", "page_bytes", "state_status", "state_bytes",
                   "sse_events"]
        for name, _ in watched:
            columns += [f"{name}_rss_kB", f"{name}_fds", f"{name}_cpu_s", f"{name}_cpu_pct"]
        samples = []
        died = []
        csv_path = os.path.join(a.out, "samples.csv")
        with open(csv_path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(columns)
            t0 = time.monotonic()
            prev_cpu, prev_t = None, None
            next_t = t0
            while True:
                now = time.monotonic()
                t = now - t0
                died = [name for name, p in watched if p.poll() is not None]
                if died:
                    break
                page = fetch(port, "/")
                state = fetch(port, "/state")
                cpu = [cpu_s(p.pid) for _, p in watched]
                row = {"t_s": round(t, 2), "load1": os.getloadavg()[0], "load5": os.getloadavg()[1],
                       "page_status": page[0], "page_bytes": page[1], "state_status": state[0],
                       "state_bytes": state[1], "sse_events": events[0]}
                for k, (name, p) in enumerate(watched):
                    row[f"{name}_rss_kB"] = rss_kB(p.pid)
                    row[f"{name}_fds"] = fd_count(p.pid)
                    row[f"{name}_cpu_s"] = cpu[k]
                    row[f"{name}_cpu_pct"] = ("" if prev_cpu is None else
                                              round(100.0 * (cpu[k] - prev_cpu[k]) / (now - prev_t), 2))
                prev_cpu, prev_t = cpu, now
                samples.append(row)
                w.writerow([row[c] for c in columns])
                f.flush()
                if t >= a.seconds:
                    break
                next_t += a.interval_s
                time.sleep(max(0.0, min(next_t, t0 + a.seconds) - time.monotonic()))
        stop.set()
        reader.join()
        if died:
            say(f"soak: {', '.join(died)} exited during the run (at {t:.0f} s); no figure is reported")
            sys.exit(1)
        r = stop_chain(procs, client, tmp, log_path)
        duration = samples[-1]["t_s"]

        # Input first: every frame, or no figure.
        short = r["expected"] - r["rows_in_file"]
        say(f"input: {r['units_seen']} units, {r['rows_in_file']} of {r['expected']} frames recorded "
            f"(shortfall {short}), {r['sim_dropped']} dropped by the simulator (pty full); client: "
            f"{r['rows']} frames recorded, lost {r['lost']}")
        for unit in sorted(r["per_unit"]):
            rows, expected = r["per_unit"][unit]
            say(f"  serial {unit}: {rows} of {expected} frames recorded")
        fetch_failures = sum(1 for s in samples if s["page_status"] != 200 or s["state_status"] != 200)
        say(f"page: {2 * len(samples)} fetches of / and /state, {fetch_failures} samples with a failed fetch; "
            f"SSE {events[0]} updates ({events[0] / duration:.1f}/s)")
        egress_short = False
        if a.egress:
            poses = len(open(os.path.join(tmp, "pose.txt")).read().split())
            can_frames = sum(1 for ln in open(os.path.join(tmp, "pose-can.log")) if "#" in ln) - 1  # the claim
            say(f"egress: {poses} MQTT pose messages received ({poses / (duration + 3):.2f}/s), "
                f"{can_frames} CAN pose frames ({can_frames / (duration + 3):.2f}/s)")
            egress_short = poses < 0.9 * 20 * duration or can_frames < 0.9 * 100 * duration
        incomplete = (egress_short or r["units_seen"] != 6 or r["sim_dropped"] > 0 or short != 0 or r["lost"] > 0
                      or r["rows"] != r["rows_in_file"] or fetch_failures > 0 or events[0] == 0)
        if incomplete:
            say("soak: the run was incomplete (frames missing or duplicated, or the page not served); "
                f"no figure is reported (samples kept in {csv_path})")
            sys.exit(1)

        say(f"duration {duration:.0f} s, {len(samples)} samples")
        half = [s for s in samples if s["t_s"] >= duration / 2]
        for name, _ in watched:
            rss = [s[f"{name}_rss_kB"] for s in samples]
            fds = [s[f"{name}_fds"] for s in samples]
            slope = slope_per_h([s["t_s"] for s in half], [s[f"{name}_rss_kB"] for s in half])
            say(f"{name:8s} RSS first {rss[0]} kB, last {rss[-1]} kB, max {max(rss)} kB, "
                f"slope over the second half {slope:+.0f} kB/h; fds min {min(fds)} max {max(fds)}")
        # CPU per 10-min window: cumulative CPU seconds at the window's edges.
        edges = [samples[0]]
        for s in samples[1:]:
            if s["t_s"] - edges[-1]["t_s"] >= WINDOW_S - a.interval_s / 2 or s is samples[-1]:
                edges.append(s)
        say("CPU, % of one core, per window (client | sim | servers total | load1 mean):")
        for e0, e1 in zip(edges, edges[1:]):
            dt = e1["t_s"] - e0["t_s"]

            def pct(name):
                return 100.0 * (e1[f"{name}_cpu_s"] - e0[f"{name}_cpu_s"]) / dt

            servers = sum(pct(f"server{i}") for i in range(1, 7))
            loads = [s["load1"] for s in samples if e0["t_s"] < s["t_s"] <= e1["t_s"]]
            say(f"  {e0['t_s'] / 60:5.1f}-{e1['t_s'] / 60:5.1f} min: {pct('client'):5.2f} | {pct('sim'):5.2f} | "
                f"{servers:5.2f} | {sum(loads) / len(loads):.2f}")
        loads = [s["load1"] for s in samples]
        say(f"load average (1 min) during the run: min {min(loads):.2f}, mean {sum(loads) / len(loads):.2f}, "
            f"max {max(loads):.2f}")
        say(f"samples: {csv_path}")
    finally:
        stop_processes(procs)
        for p in egress_procs:
            p.terminate()
            p.wait()
        with open(os.path.join(a.out, "report.txt"), "w") as f:
            f.write("\n".join(report_lines) + "\n")
        if a.keep:
            print(f"scratch kept: {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
