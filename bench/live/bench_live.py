#!/usr/bin/env python3
"""Live client benchmark (issue 9): 6 units at 1 kHz from `boomsense sim
--live` -> six boomsense-server -> boomsense-client on loopback, run twice:
recording only, then with the full online estimator (--calib), the page
server (--http) with one browser-like SSE reader and the CAN reference.
Reports client CPU (utime+stime from /proc over the run, % of one core),
recorded rows per second, and the client's own frame->joint-angle latency
histogram (kernel receive stamp of the completing frame -> angle stored for
publication).

    bench/live/bench_live.py BINDIR [--seconds S] [--calib DIR] [--crane TOML] [--fifo]

--fifo runs the client under `chrt -f 10` (SCHED_FIFO, needs root), as a
cabin computer dedicated to it would: the latency tail on this shared,
overloaded 2-core machine is the scheduler's, not the estimator's.

Not a ctest test: figures go to docs/performance.md (## live)."""

import argparse
import glob
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "test", "integration"))
from harness import free_port_block, receive, stop_processes  # noqa: E402

TICK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def sse_reader(port, stop, counter):
    s = socket.create_connection(("127.0.0.1", port))
    s.sendall(b"GET /events HTTP/1.1\r\n\r\n")
    for data in receive(s, stop, timeout_s=0.5):
        counter[0] += data.count(b"\ndata: ") + data.startswith(b"data: ")
    s.close()


def recording_completeness(paths):
    """Per unit: rows recorded against the frames its 1 kHz counter says it
    sent between its first and last recorded row (32-bit us counter, unwrapped)."""
    first, last, rows = {}, {}, {}
    wraps = {}
    for path in paths:
        with open(path) as f:
            for line in f:
                if line.startswith("#"):
                    continue
                c = line.split("\t")
                if len(c) < 13:
                    continue
                unit, usec = int(c[7]), int(c[12])
                if unit in last:
                    prev = last[unit] % (1 << 32)
                    if usec < prev and prev - usec > (1 << 31):
                        wraps[unit] = wraps.get(unit, 0) + 1
                    elif usec < prev:
                        continue  # a late row: counted, not the span's end
                    last[unit] = usec + wraps.get(unit, 0) * (1 << 32)
                else:
                    first[unit] = last[unit] = usec
                rows[unit] = rows.get(unit, 0) + 1
    per_unit = {u: (rows[u], round((last[u] - first[u]) / 1000.0) + 1) for u in rows}
    return {"units_seen": len(rows), "rows_in_file": sum(rows.values()),
            "expected": sum(e for _, e in per_unit.values()), "per_unit": per_unit}


def start_chain(bindir, tmp, estimator, calib, crane, fifo=False, fifo_inputs=False, extra_args=()):
    """Starts `boomsense sim --live` (6 pty units at real time, its CAN
    reference on tmp/can.log), a boomsense-server per unit and the client
    recording into tmp/rec_*.tsv (estimator: also --calib, the page on a free
    port and the CAN reference). fifo: the client under `chrt -f 10`;
    fifo_inputs: the simulator and the servers (the test bed and the boom's
    own computer) under it. extra_args go to the client (bench_egress.py
    adds its channels). Returns (procs, client, log_path); procs[0]
    is the simulator, procs[1:7] the servers, procs[-1] the client."""
    procs = []
    can = open(os.path.join(tmp, "can.log"), "wb")
    rt = ["chrt", "-f", "10"] if fifo_inputs else []
    procs.append(subprocess.Popen(rt + [os.path.join(bindir, "boomsense"), "sim", "--live", "--seed", "1",
                                   "--pty-dir", os.path.join(tmp, "pty"), "--duration", "0",
                                   "--config", os.path.join(os.path.dirname(crane), "sim.toml")], stdout=can,
                                  stderr=open(os.path.join(tmp, "sim.log"), "wb")))
    for i in range(1, 7):
        for _ in range(500):
            if os.path.exists(os.path.join(tmp, "pty", f"unit{i}")):
                break
            time.sleep(0.02)
    base = free_port_block(6)
    for i in range(1, 7):
        procs.append(subprocess.Popen(rt + [os.path.join(bindir, "boomsense-server"), "127.0.0.1",
                                       str(base + 2 * (i - 1)), os.path.join(tmp, "pty", f"unit{i}"),
                                       "115200"], stderr=subprocess.DEVNULL))
    cmd = (["chrt", "-f", "10"] if fifo else []) + [os.path.join(bindir, "boomsense-client"), "--count", "6", "--base-port", str(base),
           "--config", crane, "--output", os.path.join(tmp, "rec"), "--no-status"]
    if estimator:
        cmd += ["--calib", calib, "--http", "0", "--can-log", os.path.join(tmp, "can.log")]
    cmd += list(extra_args)
    log_path = os.path.join(tmp, "client.log")
    client = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                              stderr=open(log_path, "wb"))
    procs.append(client)
    return procs, client, log_path


def page_port(log_path):
    return int(re.search(r"live page on http://127\.0\.0\.1:(\d+)/", open(log_path).read()).group(1))


def stop_chain(procs, client, tmp, log_path):
    """Stops the client (SIGINT) and the simulator (SIGTERM) and says what
    arrived: the client's own counts and latency line, the frames the
    simulator dropped, and the recording's completeness."""
    client.send_signal(signal.SIGINT)
    client.wait(10)
    log = open(log_path).read()
    out = {"rows": int(re.search(r"stopped: (\d+) frames recorded", log).group(1)),
           "lost": int(re.search(r"lost (\d+)", log).group(1))}
    m = re.search(r"estimator: (\d+) joint-angle outputs, latency frame->angle p50 ([\d.]+) ms "
                  r"p99 ([\d.]+) ms max ([\d.]+) ms; from the estimator's input p50 ([\d.]+) ms p99 ([\d.]+) ms "
                  r"max ([\d.]+) ms", log)
    if m:
        out.update(outputs=int(m.group(1)), p50=float(m.group(2)), p99=float(m.group(3)),
                   max=float(m.group(4)), pp50=float(m.group(5)),
                   pp99=float(m.group(6)), pmax=float(m.group(7)))
    # Was the input complete? The simulator reports the frames it could
    # not write (a pty nobody drained) when it stops; the recording's
    # counters show every other gap, wherever it arose.
    sim = procs[0]
    sim.send_signal(signal.SIGTERM)
    sim.wait(10)
    sim_log = open(os.path.join(tmp, "sim.log")).read()
    out["sim_dropped"] = sum(int(n) for n in re.findall(r"(\d+) frames dropped", sim_log))
    if len(re.findall(r"frames dropped", sim_log)) != 6:
        raise RuntimeError("the simulator did not report its dropped frames for all 6 units")
    out.update(recording_completeness(glob.glob(os.path.join(tmp, "rec*.tsv"))))
    return out


def run(bindir, seconds, estimator, calib, crane, fifo=False, extra_args=()):
    tmp = tempfile.mkdtemp(prefix="boomsense-bench-live-")
    procs = []
    try:
        procs, client, log_path = start_chain(bindir, tmp, estimator, calib, crane, fifo, extra_args=extra_args)
        time.sleep(3.0)  # warm-up: servers connected, estimator converged
        stop = threading.Event()
        events = [0]
        reader = None
        if estimator:
            reader = threading.Thread(target=sse_reader, args=(page_port(log_path), stop, events))
            reader.start()
        c0, t0 = cpu_s(client.pid), time.monotonic()
        time.sleep(seconds)
        c1, t1 = cpu_s(client.pid), time.monotonic()
        stop.set()
        if reader:
            reader.join()
        out = stop_chain(procs, client, tmp, log_path)
        out.update(cpu_pct=100.0 * (c1 - c0) / (t1 - t0), events_per_s=events[0] / (t1 - t0),
                   measured_s=t1 - t0)
        return out
    finally:
        stop_processes(procs)
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bindir")
    ap.add_argument("--seconds", type=float, default=30)
    ap.add_argument("--calib", default=os.path.join(ROOT, "test", "live", "data", "calib"))
    ap.add_argument("--crane", default=os.path.join(ROOT, "config", "crane.toml"))
    ap.add_argument("--fifo", action="store_true", help="client under chrt -f 10")
    ap.add_argument("--min-complete", type=float, default=0.995,
                    help="refuse to report unless this share of the units' frames was recorded")
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} (cores: {os.cpu_count()}){' client SCHED_FIFO' if a.fifo else ''}")
    base = run(a.bindir, a.seconds, False, a.calib, a.crane, a.fifo)
    full = run(a.bindir, a.seconds, True, a.calib, a.crane, a.fifo)
    for name, r in (("recording only", base), ("full estimator+page", full)):
        share = r["rows_in_file"] / r["expected"] if r["expected"] else 0.0
        print(f"input, {name}: {r['units_seen']} units, {r['rows_in_file']} of {r['expected']} frames "
              f"recorded ({100 * share:.2f} %), {r['sim_dropped']} dropped by the simulator (pty full)")
        if r["units_seen"] != 6 or r["sim_dropped"] > 0 or share < a.min_complete:
            print(f"bench_live: the {name} run's input was incomplete; no figure is reported", file=sys.stderr)
            sys.exit(1)
    print(f"recording only:      client CPU {base['cpu_pct']:5.2f} % of one core, "
          f"{base['rows']} rows, lost {base['lost']}")
    print(f"full estimator+page: client CPU {full['cpu_pct']:5.2f} % of one core, "
          f"{full['rows']} rows, lost {full['lost']}, SSE {full['events_per_s']:.1f} updates/s")
    if "p99" in full:
        print(f"latency frame->angle ({full['outputs']} outputs): p50 {full['p50']:.3f} ms, "
              f"p99 {full['p99']:.3f} ms, max {full['max']:.3f} ms")
        print(f"  of which from the estimator's input: p50 {full['pp50']:.3f} ms, p99 {full['pp99']:.3f} ms, "
              f"max {full['pmax']:.3f} ms")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
