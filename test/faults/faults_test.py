#!/usr/bin/env python3
"""Faults survived by the acquisition chain, with real processes (issue 14
item 3): boomsense-replay-bytes (a pty per unit) -> boomsense-server -> UDP on
loopback -> boomsense-client (recording, online estimator, live page).
Each case injects one fault and checks what the chain promises: every valid
frame recorded once, the file whole, the error said once, the page and the
command channel still answering. Usage: faults_test.py BINDIR CASE [--sanitized]
(--sanitized: the ASan build, slower; rates and waits are relaxed)."""

import hashlib
import json
import os
import random
import re
import resource
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "test", "integration"))
from harness import (Failure, cases_in, check, tool, command, datagram, encode_frame, frame_fields,  # noqa: E402
                     free_port_pair, main, only_file, read_log, read_recording)
from acquisition_test import expect_exactly_once  # noqa: E402

CRANE = os.path.join(REPO, "config", "crane.toml")
CALIB = os.path.join(REPO, "test", "live", "data", "calib")
UNIT1 = 1193046  # crane.toml [units] 1: frames of this serial feed the estimator
SANITIZED = "--sanitized" in sys.argv
# ctest passes an empty argument where the generator expression is false.
sys.argv = [a for a in sys.argv if a and a != "--sanitized"]


def figure(text):
    """A measured figure, printed for the ctest log (docs/testing.md quotes them)."""
    print(f"figure: {text}", flush=True)


def start_chain(rig, count, *rep_args, estimator=False, client_args=(), server_env=None, preexec_fn=None,
                serial=UNIT1, rate_hz=1000):
    """Client (with the estimator and the page when asked), then a replayer
    generating `count` frames of `serial` at rate_hz, then its server.
    Returns (client, replayer, server, port, page port or None)."""
    port = free_port_pair()
    args = ["--server", "127.0.0.1", str(port), "--output", rig.path("rec"), *client_args]
    if estimator:
        args += ["--config", CRANE, "--calib", CALIB, "--http", "0"]
    client = rig.client("client", *args, stdin=subprocess.PIPE, preexec_fn=preexec_fn)
    rig.wait_for_text("client", "receiving from 1 server(s)", timeout_s=60 if SANITIZED else 10)
    page = None
    if estimator:
        page = int(re.search(r"live page on http://127\.0\.0\.1:(\d+)/", rig.stderr_of("client")).group(1))
    link = rig.path("imu")
    rep = rig.replayer("rep", link, "--generate", str(count), "--rate-hz", str(rate_hz), "--serial", str(serial),
                       "--start-delay-s", "0.8", "--log", rig.path("log"), *rep_args)
    rig.wait_for_path(link)
    srv = rig.server("srv", port, link, env=server_env)
    return client, rep, srv, port, page


def quit_client(proc):
    proc.stdin.write(b"quit\n")
    proc.stdin.flush()
    try:
        return proc.wait(timeout=30 if SANITIZED else 10)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise Failure("client did not exit on quit")


def get(port, path, timeout_s=5.0):
    """GET from the page server: (status, body, seconds taken)."""
    t0 = time.monotonic()
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=timeout_s) as r:
            body = r.read()
            return r.status, body, time.monotonic() - t0
    except OSError as e:  # refused, reset, timed out
        raise Failure(f"GET {path} on the page: {e} after {time.monotonic() - t0:.1f} s")


def state(port):
    return json.loads(get(port, "/state")[1].decode())


def unit1(st):
    return next(u for u in st.get("units", []) if u["unit"] == 1)


def settled_unit1(page, expect=None):
    """Unit 1's state once the estimator has taken what was in flight: its
    frame count unchanged over 1 s (the page's state is a snapshot; frames
    still in the server, the socket or the estimator's queue arrive after the
    replayer has ended, later on a slower build). With `expect` (the frames
    the replayer wrote) it waits for that count until the deadline: on a
    loaded machine the snapshot can stand still for a second with frames
    still queued (3996 of 4000 once, with two benchmarks beside the suite)."""
    end = time.monotonic() + (60 if SANITIZED else 15)
    last = unit1(state(page))
    while time.monotonic() < end:
        if expect is not None and last["frames"] >= expect:
            return last
        time.sleep(1.0)
        now = unit1(state(page))
        if expect is None and now["frames"] == last["frames"]:
            return now
        last = now
    return last


def stop_summary(rig):
    """(rows recorded, lost, suspect, bad) from the client's stop line."""
    m = re.search(r"stopped: (\d+) frames recorded to \S+, lost (\d+), duplicates \d+, foreign \d+, bad (\d+), "
                  r"suspect (\d+)", rig.stderr_of("client"))
    check(m, f"no stop line:\n{rig.stderr_of('client')[-1000:]}")
    return int(m.group(1)), int(m.group(2)), int(m.group(4)), int(m.group(3))


def udp_drops(port):
    """Datagrams the kernel dropped at a full receive buffer of the UDP
    socket bound to `port` (/proc/net/udp, last column), or None."""
    with open("/proc/net/udp") as f:
        for line in f.readlines()[1:]:
            c = line.split()
            if int(c[1].split(":")[1], 16) == port:
                return int(c[-1])
    return None


def wait_replayer(rep):
    check(rep.wait(timeout=120 if SANITIZED else 30) == 0, "replayer failed")
    time.sleep(0.5)


def case_sigkill(rig):
    """GIVEN a client recording 1 kHz, WHEN it is SIGKILLed mid-recording,
    THEN its file ends in a whole line, holds the first frames sent in order
    (each once), and misses at most those of the last second; a client
    restarted with the same --output makes a new file and leaves it intact."""
    client, rep, _srv, _port, _ = start_chain(rig, 4000, client_args=["--no-status"])
    path = re.search(r"recording to (\S+)", rig.stderr_of("client")).group(1)
    # Kill once 1.5 s of frames are in the file.
    end = time.monotonic() + (60 if SANITIZED else 15)
    while time.monotonic() < end and os.path.getsize(path) < 1500 * 70:
        time.sleep(0.05)
    kill_us = int(time.time() * 1e6)
    client.send_signal(signal.SIGKILL)
    check(client.wait(timeout=5) == -signal.SIGKILL, "client was not killed")
    data = open(path, "rb").read()
    digest = hashlib.sha256(data).hexdigest()
    check(data.endswith(b"\n"), f"the file ends mid-line: {data[-40:]!r}")
    rows = read_recording(path)
    # The restart: same --output, and (libfaketime) the same second as the
    # killed one's start, so its name is taken: a suffix, never the same file.
    stamp = re.search(r"_(\d{8}-\d{6})\.tsv$", path).group(1)
    env = dict(os.environ, LD_PRELOAD=tool("libfaketime"), FAKETIME_DONT_FAKE_MONOTONIC="1",
               FAKETIME=time.strftime("@%Y-%m-%d %H:%M:%S", time.strptime(stamp, "%Y%m%d-%H%M%S")))
    env["ASAN_OPTIONS"] = (env.get("ASAN_OPTIONS", "") + ":verify_asan_link_order=0").lstrip(":")
    again = rig.spawn("again", [os.path.join(rig.bindir, "boomsense-client"), "--server", "127.0.0.1",
                                str(free_port_pair()), "--output", rig.path("rec"), "--no-command-channel",
                                "--no-status"], stdin=subprocess.PIPE, env=env)
    rig.wait_for_text("again", "recording to ", timeout_s=30)
    new_path = re.search(r"recording to (\S+)", rig.stderr_of("again")).group(1)
    check(quit_client(again) == 0, "restarted client exit")
    check(os.path.abspath(new_path) != os.path.abspath(path), f"the restart reused {path}")
    if env:
        check(new_path == path[:-len(".tsv")] + "-1.tsv", f"restart in the same second wrote {new_path}, "
              f"want the killed one's name with -1")
    check(hashlib.sha256(open(path, "rb").read()).hexdigest() == digest, "the restart changed the killed recording")
    wait_replayer(rep)
    frames, _ = read_log(rig.path("log"))
    sent = [frame_fields(f) for _i, f, _t in frames]
    got = [f for f, _s, _r in rows]
    check(got == sent[:len(got)], "the killed recording is not the first frames sent, in order, each once")
    written_before = [w for _i, _f, w in frames if w < kill_us]
    missing = len(written_before) - len(got)
    lost_s = (kill_us - frames[len(got)][2]) / 1e6 if len(got) < len(frames) else 0.0
    figure(f"sigkill: {len(got)} rows in the file, {len(written_before)} frames written before the kill, "
           f"{missing} lost, the oldest lost written {lost_s:.3f} s before the kill; the restart wrote "
           f"{os.path.basename(new_path)} beside {os.path.basename(path)}")
    check(lost_s <= 1.0, f"frames written {lost_s:.3f} s before the kill are not in the file (at most 1 s)")


def case_disk_full(rig):
    """GIVEN a client with the estimator and the page, under a 64 KiB file
    size limit (SIGXFSZ ignored), WHEN the recording outgrows it, THEN one
    error line names the file, the status counts the frames not recorded,
    the page and the estimator go on, the file stops growing and ends in a
    whole line, and the stop line claims only the rows the file holds."""
    limit = 64 * 1024

    def fsize():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

    client, rep, _srv, _port, page = start_chain(rig, 3000, estimator=True, preexec_fn=fsize)
    rig.wait_for_text("client", "write failed", timeout_s=60 if SANITIZED else 15)
    path = only_file(rig.dir, "rec_")
    size_at_error = os.path.getsize(path)
    rows_before = state(page)["rows"]
    time.sleep(1.0)
    status, body, took = get(page, "/")
    check(status == 200 and b"<html" in body.lower(), "the page is not served after the write error")
    st = state(page)
    check(st["rows"] > rows_before, f"the estimator stopped after the write error ({rows_before} -> {st['rows']})")
    wait_replayer(rep)
    frames, _ = read_log(rig.path("log"))
    frames_to_estimator = settled_unit1(page, len(frames))["frames"]
    rc = quit_client(client)
    check(rc not in (0, -signal.SIGXFSZ), f"client exit {rc} (0: error ignored; -25: killed by SIGXFSZ)")
    check(os.path.getsize(path) == size_at_error, "the file grew after the write error")
    data = open(path, "rb").read()
    check(data.endswith(b"\n") and len(data) <= limit, f"{len(data)} bytes, last {data[-30:]!r}")
    rows = read_recording(path)
    sent = [frame_fields(f) for _i, f, _t in frames]
    check([f for f, _s, _r in rows] == sent[:len(rows)], "the file is not the first frames sent, in order")
    err = rig.stderr_of("client")
    errors = [ln for ln in err.splitlines() if "write failed" in ln]
    check(len(errors) == 1 and path in errors[0] and "File too large" in errors[0], f"error lines: {errors}")
    recorded, lost, _s, _b = stop_summary(rig)
    check(recorded == len(rows), f"stop line claims {recorded} rows, the file holds {len(rows)}")
    m = re.search(r"recording incomplete: (\d+) frames received were not written", err)
    check(m and recorded + int(m.group(1)) == len(frames) and lost == 0,
          f"{recorded} recorded + {m.group(1) if m else '?'} not written != {len(frames)} sent (lost {lost})")
    status_lines = [ln for ln in open(rig.path("client.out")).read().splitlines() if "not recorded" in ln]
    check(status_lines and "(write failed)" in status_lines[-1], "no status line counts the frames not recorded")
    counts = [int(re.search(r"not recorded (\d+)", ln).group(1)) for ln in status_lines]
    check(counts == sorted(counts) and counts[-1] > counts[0], f"the not-recorded count does not grow: {counts}")
    check(frames_to_estimator == len(frames), f"the estimator took {frames_to_estimator} of {len(frames)} frames")
    figure(f"disk_full: {len(rows)} rows in the {limit} B file, {m.group(1)} received and not written (counted), "
           f"{frames_to_estimator} into the estimator, page answered in {took * 1e3:.1f} ms after the error")


def faketime_env(rc_path):
    env = dict(os.environ)
    env.update({"LD_PRELOAD": tool("libfaketime"), "FAKETIME_TIMESTAMP_FILE": rc_path, "FAKETIME_NO_CACHE": "1",
                "FAKETIME_DONT_FAKE_MONOTONIC": "1"})
    # ASan wants to be first in the library list; libfaketime only wraps
    # clock_gettime/time/gettimeofday, which ASan does not intercept.
    env["ASAN_OPTIONS"] = (env.get("ASAN_OPTIONS", "") + ":verify_asan_link_order=0").lstrip(":")
    return env


def case_clock_step(rig):
    """GIVEN a server whose wall clock (libfaketime, monotonic untouched) is
    stepped -1 s, stepped back +1 s, then slewed 10 ms/s, WHEN it forwards
    1 kHz, THEN every frame is recorded once in order, each row's send time
    carries the server's clock offset at that moment (the steps where they
    happened), and the client's alignment of the unit (from the client's own
    receive clock) neither moves nor restarts."""
    rc_path = rig.path("faketime.rc")
    with open(rc_path, "w") as f:
        f.write("+0\n")
    env = faketime_env(rc_path)
    client, rep, srv, port, page = start_chain(rig, 6000, estimator=True, server_env=env)
    rig.wait_for_text("srv", "command channel on TCP", timeout_s=60 if SANITIZED else 10)
    check(command(port + 1, "ping") == "pong", "the server under libfaketime does not answer")
    # Offsets of the server's clock (true time -> offset s), set by the test.
    schedule = []

    def set_offset(off_s):
        tmp = rc_path + ".new"
        with open(tmp, "w") as f:
            f.write(f"{off_s:+.6f}\n")
        os.replace(tmp, rc_path)
        schedule.append((time.time(), off_s))

    end = time.monotonic() + (120 if SANITIZED else 20)
    while time.monotonic() < end and (not os.path.exists(rig.path("log")) or os.path.getsize(rig.path("log")) < 60000):
        time.sleep(0.05)
    set_offset(0.0)
    time.sleep(1.0)
    before = unit1(state(page))
    set_offset(-1.0)  # stepped back 1 s
    time.sleep(1.0)
    set_offset(0.0)  # stepped forward 1 s
    time.sleep(0.5)
    slew_from = time.time()
    off = 0.0
    while time.time() - slew_from < 1.5:  # slewed: 0.5 ms every 50 ms, 10 ms/s
        off -= 0.0005
        set_offset(off)
        time.sleep(0.05)
    wait_replayer(rep)
    after = settled_unit1(page)
    rc = quit_client(client)
    check(rc == 0, f"client exit {rc}")
    frames, _ = read_log(rig.path("log"))
    rows = read_recording(only_file(rig.dir, "rec_"))
    expect_exactly_once(rows, [frames], [])
    def offset_at(t_s):
        o = 0.0
        for t, v in schedule:
            if t <= t_s:
                o = v
        return o

    # The client's receive stamp is the true clock (the kernel's, not faked;
    # loopback adds ~0.1 ms): recv - send must be minus the server's offset
    # when it stamped. (The pty read latency of a loaded machine, up to
    # 0.2 s here, would blur send - write instead.)
    changes = [t for t, _v in schedule]
    checked, worst, stepped = 0, 0.0, 0
    for _fields, send_us, recv_us in rows:
        r = recv_us / 1e6
        if any(abs(r - t) < 0.1 for t in changes):
            continue  # the change lands between the server's read and its stamp
        err_s = (recv_us - send_us) / 1e6 + offset_at(r)
        worst = max(worst, abs(err_s))
        checked += 1
        stepped += abs(offset_at(r) + 1.0) < 1e-9
    check(checked > len(rows) // 2 and stepped > 500, f"only {checked} rows away from the steps ({stepped} stepped)")
    check(worst < (0.1 if SANITIZED else 0.02), f"a send time is {worst * 1e3:.1f} ms off the server's clock")
    # The slew (smaller than that bound): after it, the median of recv - send
    # follows the final offset to within 1 ms.
    final_t, final_off = schedule[-1]
    tail = sorted((r - sn) / 1e6 for _f, sn, r in rows if r / 1e6 > final_t + 0.1)
    check(len(tail) > 100, f"only {len(tail)} rows after the slew")
    slew_err_ms = (tail[len(tail) // 2] + final_off) * 1e3
    check(abs(slew_err_ms) < 1.0, f"after a {final_off * 1e3:.1f} ms slew, send times are {slew_err_ms:.2f} ms off")
    err = rig.stderr_of("client")
    check("device counter restarted" not in err, "the server's clock step restarted the unit's alignment")
    check(after["counter_restarts"] == 0, "counter restarts counted")
    moved_ms = (after["clock_offset_s"] - before["clock_offset_s"]) * 1e3
    check(abs(moved_ms) < 5.0, f"the unit's clock offset moved {moved_ms:.2f} ms across the server's clock step")
    figure(f"clock_step: {len(rows)} rows, {checked} checked, worst send-time error {worst * 1e3:.2f} ms, "
           f"after the {final_off * 1e3:.1f} ms slew the median {slew_err_ms:.3f} ms, "
           f"{stepped} rows carried the -1 s step; unit 1 offset moved {moved_ms:.3f} ms, alignment restarts 0")
    rig.stop(srv, signal.SIGTERM)


def case_power_cycle(rig):
    """GIVEN a unit streaming 1 kHz into the estimator, WHEN it is
    power-cycled (1 s without power, its counter restarts at 0), THEN the
    client says once that unit 1 restarted, the alignment re-locks to the new
    counter (its offset moves by what the counters say), and every frame,
    before and after, is recorded once and taken by the estimator."""
    client, rep, _srv, _port, page = start_chain(rig, 4000, "--power-cycle-after", "2000", "--unplug-for-s", "1.0",
                                                 estimator=True)
    end = time.monotonic() + (120 if SANITIZED else 20)
    before = None
    while time.monotonic() < end:
        u = unit1(state(page))
        if u["frames"] > 1000:
            before = u
            break
        time.sleep(0.1)
    check(before and before["frames"] < 2000, f"unit 1 state before the power cycle: {before}")
    wait_replayer(rep)
    after = settled_unit1(page, 4000)
    rc = quit_client(client)
    check(rc == 0, f"client exit {rc}")
    frames, _ = read_log(rig.path("log"))
    check(len(frames) == 4000, f"replayer wrote {len(frames)} frames")
    rows = read_recording(only_file(rig.dir, "rec_"))
    expect_exactly_once(rows, [frames], [])
    check(after["frames"] == 4000, f"the estimator took {after['frames']} of 4000 frames")
    err = rig.stderr_of("client")
    said = [ln for ln in err.splitlines() if "device counter restarted" in ln]
    check(len(said) == 1 and f"unit 1 (serial {UNIT1})" in said[0], f"restart lines: {said}")
    check(after["counter_restarts"] == 1, f"counter_restarts {after['counter_restarts']}")
    # Cabin - device offset: the counter lost (old count at frame 2000) plus the
    # time the unit was off (write of frame 2000 - write of frame 1999).
    dev = {i: struct.unpack(">I", f[18:22])[0] for i, f, _w in frames}
    wt = {i: w for i, _f, w in frames}
    want_ms = ((wt[2000] - wt[1999]) - (dev[2000] - dev[1999])) / 1e3
    moved_ms = (after["clock_offset_s"] - before["clock_offset_s"]) * 1e3
    check(abs(moved_ms - want_ms) < (50 if SANITIZED else 20),
          f"offset moved {moved_ms:.1f} ms across the power cycle, the counters say {want_ms:.1f} ms")
    figure(f"power_cycle: 4000 frames sent, {len(rows)} recorded, {after['frames']} into the estimator; "
           f"offset re-locked to {moved_ms:.1f} ms (counters: {want_ms:.1f} ms)")


def case_garbage(rig):
    """GIVEN a unit whose line carries a corrupted copy or random bytes before
    every frame, at 2 kHz, WHEN it streams into the server and the estimator,
    THEN every valid frame is recorded once and taken by the estimator, none
    of the corrupted, and the command channel answers a normal request."""
    rate = 1000 if SANITIZED else 2000
    client, rep, _srv, port, page = start_chain(rig, 6000, "--faults-every", "1", "--seed", "7", estimator=True,
                                                rate_hz=rate)
    rig.wait_for_text("srv", "command channel on TCP")
    time.sleep(1.5)
    t0 = time.monotonic()
    reply = command(port + 1, "status")
    took = time.monotonic() - t0
    check(reply.startswith("status "), f"status reply under the garbage: {reply}")
    wait_replayer(rep)
    status = command(port + 1, "status")
    frames, corrupt = read_log(rig.path("log"))
    est = settled_unit1(page, len(frames))["frames"]
    check(quit_client(client) == 0, "client exit")
    rows = read_recording(only_file(rig.dir, "rec_"))
    expect_exactly_once(rows, [frames], corrupt)
    check(est == len(frames), f"the estimator took {est} of {len(frames)} frames")
    skipped = re.search(r"bytes_skipped=(\d+)", status)
    fails = re.search(r"checksum_failures=(\d+)", status)
    check(skipped and fails and int(fails.group(1)) > 0, f"status: {status}")
    figure(f"garbage: {len(frames)} valid frames at {rate} Hz with {len(corrupt)} corrupted copies and "
           f"{skipped.group(1)} bytes skipped, {len(rows)} recorded, {est} into the estimator; "
           f"status answered in {took * 1e3:.1f} ms")


def case_datagram_flood(rig):
    """GIVEN a client recording a server's 1 kHz, WHEN datagrams flood its
    port from the server's own address (garbage, random sessions, the live
    session far ahead), THEN every real frame is recorded once and taken by
    the estimator, no flood frame is, the flood is counted, and the page
    answers a normal request."""
    client, rep, srv, port, page = start_chain(rig, 4000, estimator=True)
    rig.wait_for_text("srv", "command channel on TCP")
    status = ""
    end = time.monotonic() + 10
    while time.monotonic() < end and "frames_sent=0 " in (status or "frames_sent=0 "):
        status = command(port + 1, "status")
        time.sleep(0.1)
    session = int(re.search(r"session=([0-9a-f]+)", status).group(1), 16)
    stop = threading.Event()
    sent = [0]
    # Datagrams per second: 2 to 5 times the real stream. The client's 1 MiB
    # receive buffer holds ~1000 datagrams, so faster floods measure how long
    # a loaded CI machine deschedules it, not the client (docs/acquisition.md).
    rate = int(os.environ.get("FAULTS_FLOOD_RATE", 2000 if SANITIZED else 5000))

    def flood():
        rng = random.Random(3)
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        batch = rate // 100
        next_t = time.monotonic()
        while not stop.is_set():
            for _ in range(batch):
                kind = rng.randrange(3)
                if kind == 0:
                    d = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 60)))
                elif kind == 1:
                    d = datagram(rng.getrandbits(32), rng.getrandbits(32), encode_frame(0xF1F1F1, usec=1), 1)
                else:
                    d = datagram(session, rng.getrandbits(32) | 0x40000000, encode_frame(0xF1F1F1, usec=2),
                                 1_700_000_000_000_000)
                try:
                    s.sendto(d, ("127.0.0.1", port))
                    sent[0] += 1
                except OSError:
                    pass
            next_t += 0.01
            time.sleep(max(0.0, next_t - time.monotonic()))
        s.close()

    flooder = threading.Thread(target=flood)
    flooder.start()
    try:
        time.sleep(1.0)
        _st, _body, took = get(page, "/state")
    finally:
        wait_replayer(rep)
        stop.set()
        flooder.join()
    est = settled_unit1(page)["frames"]
    drops = udp_drops(port)
    check(quit_client(client) == 0, "client exit")
    frames, _ = read_log(rig.path("log"))
    rows = read_recording(only_file(rig.dir, "rec_"))
    check(0xF1F1F1 not in {f[7] for f, _s, _r in rows}, "a flood frame was recorded")
    try:
        expect_exactly_once(rows, [frames], [])
    except Failure as e:
        raise Failure(f"{e} (the kernel dropped {drops} datagrams at the client's full receive buffer)")
    check(est == len(frames), f"the estimator took {est} of {len(frames)} frames")
    _rec, lost, suspect, bad = stop_summary(rig)
    check(bad > 0 and lost == 0, f"flood not counted as bad (bad {bad}, suspect {suspect}, lost {lost})")
    figure(f"datagram_flood: {sent[0]} flood datagrams (~{rate}/s) from the server's address, {len(frames)} real "
           f"frames sent, {len(rows)} recorded, {est} into the estimator, bad {bad}, suspect {suspect}, "
           f"kernel drops {drops}; "
           f"/state answered in {took * 1e3:.1f} ms")
    rig.stop(srv, signal.SIGTERM)


def case_command_flood(rig):
    """GIVEN a server forwarding 1 kHz (the client's command link pinging),
    WHEN 100 TCP clients connect to its command channel and stay silent or
    send half a line, THEN a normal request is answered at once, every frame
    is recorded once, and the client's own link keeps working."""
    client, rep, srv, port, _ = start_chain(rig, 4000)
    rig.wait_for_text("srv", "command channel on TCP")
    # The client's link is up (it retries every 2 s) and has pinged.
    rig.wait_for_text("client", f"command channel 127.0.0.1:{port + 1} connected", timeout_s=30 if SANITIZED else 10)
    time.sleep(0.5)
    idle = []
    for i in range(100):
        c = socket.create_connection(("127.0.0.1", port + 1), timeout=5)
        if i % 2:
            c.sendall(b"sta")  # half a line, never finished
        idle.append(c)
    time.sleep(0.2)
    t0 = time.monotonic()
    reply = command(port + 1, "ping")
    took = time.monotonic() - t0
    check(reply == "pong", f"a normal request under 100 half-open connections got {reply!r}")
    status = command(port + 1, "status")
    check(status.startswith("status "), f"status: {status}")
    # A line typed into the client goes to the server over its own link.
    client.stdin.write(b"status\n")
    client.stdin.flush()
    wait_replayer(rep)
    for c in idle:
        c.close()
    out = open(rig.path("client.out")).read()
    check(f"server 127.0.0.1:{port + 1}: status device=" in out, "the client's command link was lost in the flood")
    check(quit_client(client) == 0, "client exit")
    frames, _ = read_log(rig.path("log"))
    rows = read_recording(only_file(rig.dir, "rec_"))
    expect_exactly_once(rows, [frames], [])
    err = rig.stderr_of("srv")
    check("closing the longest silent" in err, "the server logged no eviction")
    figure(f"command_flood: 100 half-open connections on the command channel (limit 32), ping answered in "
           f"{took * 1e3:.1f} ms, {len(frames)} frames sent, {len(rows)} recorded")
    rig.stop(srv, signal.SIGTERM)


def case_page_flood(rig):
    """GIVEN the client's page server (limit 64 connections), WHEN 100 slow
    clients connect and send a byte a second, THEN a normal GET /state is
    answered at once, every frame is recorded once and taken by the estimator."""
    client, rep, _srv, _port, page = start_chain(rig, 4000, estimator=True)
    stop = threading.Event()
    slow = []
    for _ in range(100):
        c = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        c.settimeout(0.2)
        try:
            c.connect(("127.0.0.1", page))
        except OSError:
            pass  # the backlog is full (a server that stopped accepting): still one of the flood
        c.setblocking(False)
        slow.append(c)

    def trickle():
        request = b"GET /state HTTP/1.1\r\nHost: x\r\n\r\n"
        k = 0
        while not stop.wait(1.0):
            for c in slow:
                try:
                    c.send(request[k % len(request):k % len(request) + 1])
                except OSError:
                    pass
            k += 1

    t = threading.Thread(target=trickle)
    t.start()
    try:
        time.sleep(2.5)
        status, body, took = get(page, "/state", timeout_s=5)
        check(status == 200 and body.startswith(b"{"), f"GET /state under 100 slow clients: {status}")
        _s, page_body, took_page = get(page, "/")
        check(b"<html" in page_body.lower(), "GET / under 100 slow clients: no page")
    finally:
        stop.set()
        t.join()
    wait_replayer(rep)
    est = settled_unit1(page)["frames"]
    for c in slow:
        c.close()
    check(quit_client(client) == 0, "client exit")
    frames, _ = read_log(rig.path("log"))
    rows = read_recording(only_file(rig.dir, "rec_"))
    expect_exactly_once(rows, [frames], [])
    check(est == len(frames), f"the estimator took {est} of {len(frames)} frames")
    figure(f"page_flood: 100 slow page clients (limit 64), /state answered in {took * 1e3:.1f} ms, / in "
           f"{took_page * 1e3:.1f} ms; {len(frames)} frames sent, {len(rows)} recorded, {est} into the estimator")


CASES = cases_in(globals())  # every case_NAME function, as NAME

if __name__ == "__main__":
    sys.exit(main(CASES))
