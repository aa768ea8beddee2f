#!/usr/bin/env python3
"""A fleet on one broker (issue 27): N cranes' telemetry into one mosquitto
on loopback, the publisher the client's own (bench_fleet_publisher: N
live::MqttPublisher, or live::SparkplugPublisher with --sparkplug, each on
its thread), fed by replayed estimates: `boomsense replay` of the golden
recording (test/golden) gives the A.csv, every crane loops over it from
another row. One subscriber (mosquitto_sub) takes everything, as a fleet
dashboard would.

    bench/fleet/bench_fleet.py BINDIR [--seconds S] [--runs N:HZ[:sparkplug],...]

Default runs: 10, 50 and 200 cranes at 20 Hz (the client's default pose
rate), then 200 cranes at 50, 100, 200 Hz, and 400 at 200 Hz to find where
one broker saturates, and 200 cranes at 20 Hz in Sparkplug B.

Per run: pose messages offered (cranes x rate x seconds), published (the
publishers' own count; the rest they dropped because their socket was still
busy: the client's rule, an old pose is worthless), delivered (what the
subscriber received), messages per second delivered, loss (1 - delivered /
offered), and the CPU of the broker, of the publishing process and of the
subscriber (utime + stime from /proc over the publishing window, from the
publisher's "running" line to its end line; the subscriber's until it has
drained, 1 s later; in % of one core).

Input check before any figure: the replayed A.csv has exactly the rows of
the reviewed test/golden/expected_angles.csv and equals it within 0.01 deg;
every crane connected (and, in Sparkplug, was born) before the run; the
publisher printed its end line. Otherwise the run prints no figure and the
script exits 1. Figures: docs/performance.md, "fleet"."""

import argparse
import csv
import getpass
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "test", "integration"))
from harness import free_port_pair  # noqa: E402

TICK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime, stime


def replay_estimates(bindir, tmp):
    golden = os.path.join(ROOT, "test", "golden")
    out = os.path.join(tmp, "A.csv")
    subprocess.run([os.path.join(bindir, "boomsense"), "replay", "--config", os.path.join(ROOT, "config", "crane.toml"),
                    "--calib", os.path.join(golden, "calib"), "--can", os.path.join(golden, "can.log"),
                    "--angles", out, os.path.join(golden, "recording.tsv")],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    got = list(csv.reader(open(out)))
    want = list(csv.reader(open(os.path.join(golden, "expected_angles.csv"))))
    if got[0] != want[0] or len(got) != len(want):
        sys.exit(f"bench_fleet: the replay gave {len(got) - 1} estimates, the golden file has {len(want) - 1}: "
                 "input incomplete, no figure")
    for a, b in zip(got[1:], want[1:]):
        if any(abs(float(x) - float(y)) > 0.01 for x, y in zip(a[1:], b[1:])) or abs(float(a[0]) - float(b[0])) > 1e-6:
            sys.exit(f"bench_fleet: the replay differs from the golden estimates ({a} vs {b}): no figure")
    return out, len(got) - 1


def run(bindir, angles, tmp, cranes, hz, seconds, sparkplug):
    port = free_port_pair() + 1
    conf = os.path.join(tmp, f"mosquitto-{port}.conf")
    with open(conf, "w") as f:
        # max_queued_messages: the subscriber's queue, as large as a dashboard's would be set.
        f.write(f"user {getpass.getuser()}\nlistener {port} 127.0.0.1\nallow_anonymous true\n"
                "max_queued_messages 100000\nmax_inflight_messages 0\n")
    broker = subprocess.Popen([shutil.which("mosquitto"), "-c", conf], stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    sub_path = os.path.join(tmp, f"sub-{port}.txt")
    topic = "spBv1.0/#" if sparkplug else "boomsense/+/pose"
    sub = subprocess.Popen([shutil.which("mosquitto_sub"), "-h", "127.0.0.1", "-p", str(port), "-t", topic, "-F", "%t"],
                           stdout=open(sub_path, "wb"), stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    cmd = [os.path.join(bindir, "bench_fleet_publisher"), "--port", str(port), "--cranes", str(cranes), "--pose-hz",
           str(hz), "--seconds", str(seconds), "--angles", angles]
    if sparkplug:
        cmd += ["--sparkplug", "fleet"]
    pub = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # CPU over the publishing window: from the publisher's "running" (all
    # connected) to its end line (printed before it tears its publishers down).
    out_lines = []
    b0 = s0 = p0 = None
    t0 = time.time()
    for ln in pub.stdout:
        out_lines.append(ln)
        if ln.startswith("running"):
            b0, s0, p0, t0 = cpu_s(broker.pid), cpu_s(sub.pid), cpu_s(pub.pid), time.time()
        if ln.startswith("fleet:"):
            b1, p1, t1 = cpu_s(broker.pid), cpu_s(pub.pid), time.time()
            break
    rest, err = pub.communicate()
    out = "".join(out_lines) + rest
    time.sleep(1.0)  # the broker's queue drains to the subscriber
    s1 = cpu_s(sub.pid)
    sub.terminate()
    sub.wait()
    broker.terminate()
    broker.wait()
    if b0 is None or not any(ln.startswith("fleet:") for ln in out_lines):
        return None, f"publisher failed: {err.strip()[-300:]}"
    wall = t1 - t0
    b_cpu, p_cpu, s_cpu = b1 - b0, p1 - p0, s1 - s0
    line = next((ln for ln in out.splitlines() if ln.startswith("fleet:")), None)
    if pub.returncode != 0 or line is None:
        return None, f"publisher failed: {err.strip()[-300:]}"
    f = line.split()
    vals = {f[i]: f[i + 1] for i in range(1, len(f) - 1, 2)}
    if int(vals["connected"]) != cranes:
        return None, f"only {vals['connected']} of {cranes} cranes connected (born) before the run"
    topics = [ln.strip() for ln in open(sub_path, errors="replace")]
    if sparkplug:
        delivered = sum(1 for t in topics if "/DDATA/" in t and t.endswith("/boom"))
    else:
        delivered = len(topics)
    offered, published = int(vals["offered"]), int(vals["published"])
    return {
        "cranes": cranes, "hz": hz, "sparkplug": sparkplug, "offered": offered, "published": published,
        "delivered": delivered, "rate": delivered / seconds, "loss": 1 - delivered / offered if offered else 1,
        "broker_cpu": 100 * b_cpu / wall, "pub_cpu": 100 * p_cpu / wall, "sub_cpu": 100 * s_cpu / (wall + 1.0),
    }, None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bindir")
    ap.add_argument("--seconds", type=float, default=20)
    ap.add_argument("--runs", default="10:20,50:20,200:20,200:50,200:100,200:200,400:200,200:20:sparkplug")
    a = ap.parse_args()
    for t in ("mosquitto", "mosquitto_sub"):
        if not shutil.which(t):
            sys.exit(f"bench_fleet: {t} is needed (Debian mosquitto, mosquitto-clients)")
    tmp = tempfile.mkdtemp(prefix="boomsense-bench-fleet-")
    try:
        angles, n = replay_estimates(a.bindir, tmp)
        print(f"estimates: {n} rows replayed from test/golden, equal to expected_angles.csv; load average "
              f"{os.getloadavg()[0]:.2f} (cores: {os.cpu_count()}); mosquitto "
              f"{subprocess.run(['dpkg-query', '-W', '-f=${Version}', 'mosquitto'], capture_output=True, text=True).stdout}")
        print("| cranes | format | pose rate per crane | nominal msg/s | offered msg/s | delivered msg/s | loss | dropped at the "
              "publisher | broker CPU | publishers' CPU | subscriber CPU |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        failed = False
        for spec in a.runs.split(","):
            parts = spec.split(":")
            cranes, hz, sparkplug = int(parts[0]), float(parts[1]), len(parts) > 2 and parts[2] == "sparkplug"
            r, why = run(a.bindir, angles, tmp, cranes, hz, a.seconds, sparkplug)
            if r is None:
                print(f"| {cranes} | {'Sparkplug B' if sparkplug else 'JSON'} | {hz:g} Hz | run refused: {why} |")
                failed = True
                continue
            print(f"| {cranes} | {'Sparkplug B' if sparkplug else 'JSON'} | {hz:g} Hz | {cranes * hz:.0f} | {r['offered'] / a.seconds:.0f} | "
                  f"{r['rate']:.0f} | {100 * r['loss']:.2f} % | {r['offered'] - r['published']} | "
                  f"{r['broker_cpu']:.0f} % | {r['pub_cpu']:.0f} % | {r['sub_cpu']:.0f} % |", flush=True)
        return 1 if failed else 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
