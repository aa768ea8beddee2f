#!/usr/bin/env python3
"""Regression tests of issue 24 (hardening, round two), with real processes,
real loopback sockets, real files and FIFOs, the real mosquitto broker: each
case is one class of failure found by the probe.
Usage: hardening2_test.py BINDIR CASE [--sanitized]."""

import fcntl
import getpass
import os
import re
import select
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "test", "integration"))
from harness import (Failure, cases_in, check, datagram, encode_frame, free_port_block, free_port_pair,  # noqa: E402
                     main, only_file, read_recording, scaled, tool, wait_until)

CRANE = os.path.join(REPO, "config", "crane.toml")
SIM = os.path.join(REPO, "config", "sim.toml")
CALIB = os.path.join(REPO, "test", "live", "data", "calib")
UNIT1 = 1193046  # crane.toml [units] 1
SANITIZED = "--sanitized" in sys.argv
sys.argv = [a for a in sys.argv if a and a != "--sanitized"]


def figure(text):
    """What the case gives now, for the ctest log (the issue's closing note quotes it)."""
    print(f"figure: {text}", flush=True)


def program(rig, name):
    return os.path.join(os.path.abspath(rig.bindir), name)


def run(rig, name, *args, timeout=60, **kw):
    """Runs a program to its end: (exit status, stdout, stderr)."""
    try:
        p = subprocess.run([program(rig, name), *args], capture_output=True, timeout=scaled(timeout), cwd=rig.dir,
                           **kw)
    except subprocess.TimeoutExpired:
        raise Failure(f"{name} {' '.join(args)[:300]}: still running after {scaled(timeout):.0f} s")
    return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")


def error_lines(err):
    return [ln for ln in err.splitlines() if ln.strip()]


def one_line_error(err, needle, what):
    lines = error_lines(err)
    check(len(lines) == 1 and needle in lines[0], f"{what}: stderr {err[-600:]!r}, want one line with {needle!r}")
    return lines[0]


def client_with_stdout(rig, tag, stdout, *args, stdin=subprocess.DEVNULL):
    """boomsense-client with its stdout (status lines, the --live view) where given."""
    return rig.spawn(tag, [program(rig, "boomsense-client"), *args], stdout=stdout, stdin=stdin)


def log_lines(rig, tag, needle):
    return [ln for ln in rig.stderr_of(tag).splitlines() if needle in ln]


class UdpServer:
    """A stand-in for boomsense-server: datagrams of `serials` at `rate_hz`
    frames per second each, in batches every 10 ms, from 127.0.0.1, on a
    thread until stop()."""

    def __init__(self, port, serials, rate_hz=1000, session=0x5EED0001):
        self.port, self.serials, self.rate_hz, self.session = port, serials, rate_hz, session
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.seq = 0
        self.sent = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self):
        self._thread.start()
        return self

    def _run(self):
        per_batch = max(1, self.rate_hz // 100)
        t_next = time.monotonic()
        while not self._stop.is_set():
            for _ in range(per_batch):
                for serial in self.serials:
                    now_us = int(time.time() * 1e6)
                    frame = encode_frame(serial, usec=(self.seq * 1000) & 0xFFFFFFFF)
                    self.sock.sendto(datagram(self.session, self.seq, frame, now_us), ("127.0.0.1", self.port))
                    self.seq += 1
                    self.sent += 1
            t_next += 0.01
            time.sleep(max(0.0, t_next - time.monotonic()))

    def stop(self):
        self._stop.set()
        self._thread.join()
        self.sock.close()


def start_sim_chain(rig):
    """`boomsense sim --live` (six ptys) -> six boomsense-server: the chain
    that gives the estimator a real pose. Returns the first port."""
    pty = rig.path("pty")
    rig.spawn("sim", [program(rig, "boomsense"), "sim", "--live", "--programme", "still", "--seed", "1",
                      "--pty-dir", pty, "--duration", "0", "--config", SIM], stdout=subprocess.DEVNULL)
    for i in range(1, 7):
        rig.wait_for_path(os.path.join(pty, f"unit{i}"), 60)
    base = free_port_block(6)
    for i in range(1, 7):
        rig.server(f"srv{i}", base + 2 * (i - 1), os.path.join(pty, f"unit{i}"))
    return base


def candump_lines(data):
    return [ln for ln in data.decode(errors="replace").splitlines() if ln.strip()]


CANDUMP = re.compile(r"^\((\d+)\.(\d{6})\) can0 ([0-9A-F]{8})#([0-9A-F]*)$")


def is_claim(line):
    m = CANDUMP.match(line)
    return bool(m) and m.group(3)[2:4] == "EE"


# ---------------------------------------------------------------- item 1


def case_can_fifo_stall(rig):
    """GIVEN the client estimating a real pose and writing it at 1 kHz into a
    FIFO, WHEN the FIFO's reader stops reading for several times what the
    pipe holds (64 KiB: about 1.5 s at 1 kHz), THEN the recording goes on
    without a gap, the status line goes on, --duration-s ends the run on
    time, the CAN output says once that it drops the pose and counts it, and
    the reader gets fresh poses again when it reads again."""
    base = start_sim_chain(rig)
    fifo = rig.path("pose.fifo")
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # a reader before the client opens it
    duration = scaled(15)
    out = open(rig.path("client.out"), "wb")
    client = client_with_stdout(rig, "client", out, "--count", "6", "--base-port", str(base), "--config", CRANE,
                                    "--calib", CALIB, "--can-out-log", fifo, "--can-out-hz", "1000",
                                    "--output", rig.path("rec"), "--duration-s", str(duration),
                                    "--no-command-channel")
    t_start = time.monotonic()
    got = b""

    def read_some():
        nonlocal got
        while True:
            try:
                chunk = os.read(reader, 65536)
            except BlockingIOError:
                return
            if not chunk:
                return
            got += chunk

    # Until the estimator gives a pose (the claim comes first, then poses).
    def poses():
        read_some()
        return sum(1 for ln in candump_lines(got) if CANDUMP.match(ln) and not is_claim(ln))
    wait_until(lambda: client.poll() is not None or poses() >= 200, 90,
               "no pose on the FIFO within 90 s:\n" + rig.stderr_of("client")[-800:], 0.05)
    check(client.poll() is None, "client exited: " + rig.stderr_of("client")[-800:])
    t_poses = time.monotonic() - t_start
    check(is_claim(candump_lines(got)[0]), f"the first line is not the address claim: {candump_lines(got)[:2]}")
    # The reader stalls: several times what the pipe holds.
    stall_s = 8.0
    check(t_poses + stall_s + 2 < duration, f"the first poses came after {t_poses:.1f} s: no time left for the stall")
    t_stall = time.time()
    rec = only_file(rig.dir, "rec_")
    size_before = os.path.getsize(rec)
    status_before = open(rig.path("client.out"), "rb").read().count(b"\n")
    time.sleep(stall_s)
    size_after = os.path.getsize(rec)
    status_after = open(rig.path("client.out"), "rb").read().count(b"\n")
    check(client.poll() is None, "client exited during the stall: " + rig.stderr_of("client")[-800:])
    t_resume = time.time()
    # The reader reads again, to the end: what the pipe held, then fresh poses.
    draining = threading.Event()

    def drain():
        while not draining.is_set():
            select.select([reader], [], [], 0.1)
            read_some()
    drainer = threading.Thread(target=drain)
    drainer.start()
    try:
        # --duration-s ends the run.
        rc = client.wait(timeout=max(1.0, duration - (time.monotonic() - t_start)) + scaled(15))
    finally:
        draining.set()
        drainer.join()
    t_end = time.monotonic() - t_start
    read_some()
    os.close(reader)
    fresh = [ln for ln in candump_lines(got) if CANDUMP.match(ln) and not is_claim(ln)
             and int(CANDUMP.match(ln).group(1)) + int(CANDUMP.match(ln).group(2)) * 1e-6 > t_resume]
    check(rc == 0, f"client exit {rc}: " + rig.stderr_of("client")[-800:])
    check(size_after > size_before + 1_000_000 * min(1.0, 4 / scaled(1)),
          f"the recording grew {size_after - size_before} bytes in {stall_s} s of stall")
    check(status_after - status_before >= stall_s - 2, f"{status_after - status_before} status lines in {stall_s} s")
    check(fresh, "no fresh pose reached the reader after it read again")
    # Every unit recorded without a gap over the stall (the client's loop never waited).
    rows = read_recording(rec)
    by_serial = {}
    for f, _s, recv in rows:
        by_serial.setdefault(f[7], []).append(recv)
    check(len(by_serial) == 6, f"{len(by_serial)} units recorded")
    worst = 0.0
    for serial, recvs in by_serial.items():
        inside = [r for r in recvs if t_stall * 1e6 - 1e6 <= r <= t_resume * 1e6 + 1e6]
        gaps = [(b - a) * 1e-6 for a, b in zip(inside, inside[1:])]
        # (Under the sanitizers the estimator itself can fall behind at 6 kHz
        # and the kernel drop datagrams: a wider bound, still far below the
        # whole stall a waiting loop would leave.)
        check(inside and max(gaps) < (3.0 if SANITIZED else 0.5),
              f"unit {serial}: a gap of {max(gaps or [0]):.2f} s in the stall")
        worst = max(worst, max(gaps))
    warn = log_lines(rig, "client", "pose messages are dropped")
    check(len(warn) == 1 and "FIFO is full" in warn[0], f"the drop is not said exactly once: {warn}")
    m = re.search(r"CAN output: (\d+) pose messages sent, (\d+) dropped", rig.stderr_of("client"))
    check(m and int(m.group(2)) > 0, "the stop report does not count the dropped poses:\n"
          + rig.stderr_of("client")[-800:])
    figure(f"can_fifo_stall: first poses after {t_poses:.1f} s; reader stalled {stall_s:.0f} s at 1 kHz: "
           f"recording grew {(size_after - size_before) / 1e6:.1f} MB, {status_after - status_before} status lines, "
           f"largest receive gap {worst * 1e3:.0f} ms; {m.group(1)} sent, {m.group(2)} dropped (said once), "
           f"{len(fresh)} fresh poses read after the stall; exit 0 at {t_end:.1f} s of --duration-s {duration:.0f}")


def case_can_fifo_no_reader(rig):
    """GIVEN a FIFO with no reader, WHEN the client starts with it as
    --can-out-log, THEN it is ready at once (records, status line), says once
    that the pose is dropped; a reader that opens the FIFO later gets the
    address claim first; a reader that closes it and another that comes get
    the claim again; --duration-s ends the run."""
    port = free_port_pair()
    fifo = rig.path("pose.fifo")
    os.mkfifo(fifo)
    sender = UdpServer(port, [UNIT1]).start()
    try:
        duration = scaled(12)
        out = open(rig.path("client.out"), "wb")
        t0 = time.monotonic()
        client = client_with_stdout(rig, "client", out, "--server", "127.0.0.1", str(port), "--config", CRANE,
                                        "--calib", CALIB, "--can-out-log", fifo, "--output", rig.path("rec"),
                                        "--duration-s", str(duration), "--no-command-channel")
        rig.wait_for_text("client", "receiving from 1 server(s)", 20)
        wait_until(lambda: log_lines(rig, "client", "pose messages are dropped"), 10, "the drop is not said", 0.05)
        check(client.poll() is None, "client exited: " + rig.stderr_of("client")[-600:])
        claims = []
        for attempt in range(2):  # a reader, it closes; another one
            r = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
            data = b""
            end = time.monotonic() + scaled(5)
            while time.monotonic() < end and not candump_lines(data):
                select.select([r], [], [], 0.1)
                try:
                    data += os.read(r, 4096)
                except BlockingIOError:
                    pass
            os.close(r)
            lines = candump_lines(data)
            check(lines and is_claim(lines[0]), f"reader {attempt + 1}: first line {lines[:1]}, not the claim")
            claims.append(lines[0])
            time.sleep(0.5)
        rc = client.wait(timeout=duration + scaled(15))
        took = time.monotonic() - t0
    finally:
        sender.stop()
    check(rc == 0, f"client exit {rc}: " + rig.stderr_of("client")[-600:])
    warn = log_lines(rig, "client", "pose messages are dropped")
    check(len(warn) == 1 and "no reader" in warn[0], f"said {len(warn)} times: {warn}")
    rows = read_recording(only_file(rig.dir, "rec_"))
    check(len(rows) > 0.5 * sender.sent, f"{len(rows)} rows recorded of {sender.sent} sent")
    status = open(rig.path("client.out"), "rb").read().count(b"\n")
    check(status >= duration - 3, f"{status} status lines in {duration} s")
    figure(f"can_fifo_no_reader: ready at once, {len(rows)} of {sender.sent} frames recorded, {status} status "
           f"lines, the drop said once, the claim to each of 2 readers, exit 0 after {took:.1f} s "
           f"(--duration-s {duration:.0f})")


def small_pipe():
    """A pipe that holds 4 KiB (F_SETPIPE_SZ), whose reader never reads."""
    r, w = os.pipe()
    fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, 4096)
    return r, w


def case_slow_terminal(rig):
    """GIVEN the client recording to a file, WHEN its stdout is a pipe nobody
    reads (4 KiB: full within seconds), carrying the --live view, or the
    status line of 100 servers, THEN the recording goes on, the run ends at
    --duration-s (the view's thread does not hold the exit either), and the
    status lines not shown are said once and counted."""
    figures = []
    for what, extra in (("--live view", ["--config", CRANE, "--calib", CALIB, "--live"]), ("status line", [])):
        count = 100
        duration = scaled(8)
        # 100 servers' ports, free when picked: a test running beside this
        # one may bind one of them before the client does. The client then
        # exits at once naming it; a fresh block is tried (at most twice).
        for attempt in range(3):
            base = free_port_block(count)
            r, w = small_pipe()
            sender = UdpServer(base, [UNIT1]).start()
            tag = ("live" if extra else "status") + (str(attempt) if attempt else "")
            try:
                t0 = time.monotonic()
                client = client_with_stdout(rig, tag, w, "--count", str(count), "--base-port", str(base), *extra,
                                            "--output", rig.path(tag), "--duration-s", str(duration),
                                            "--no-command-channel")
                os.close(w)
                try:
                    rc = client.wait(timeout=duration + scaled(15))
                except subprocess.TimeoutExpired:
                    raise Failure(f"{what}: the client did not end at --duration-s with its stdout not read")
                took = time.monotonic() - t0
            finally:
                sender.stop()
                os.close(r)
            if rc == 0 or "Address already in use" not in rig.stderr_of(tag):
                break
        check(rc == 0, f"{what}: client exit {rc}: " + rig.stderr_of(tag)[-600:])
        rows = read_recording(only_file(rig.dir, tag + "_"))
        check(len(rows) > 0.5 * sender.sent, f"{what}: {len(rows)} of {sender.sent} frames recorded")
        if not extra:
            said = log_lines(rig, tag, "stdout is not being read")
            m = re.search(r"; (\d+) status line\(s\) not shown", rig.stderr_of(tag))
            check(len(said) == 1 and m and int(m.group(1)) > 0, f"status lines dropped: said {said}, counted {m}")
            figures.append(f"{what}: {len(rows)} of {sender.sent} frames recorded, {m.group(1)} status lines not "
                           f"shown (said once), exit 0 after {took:.1f} s")
        else:
            figures.append(f"{what}: {len(rows)} of {sender.sent} frames recorded, exit 0 after {took:.1f} s")
    figure(f"slow_terminal: stdout a 4 KiB pipe never read, --duration-s {duration:.0f}: " + "; ".join(figures))


# ---------------------------------------------------------------- item 2


def case_same_output(rig):
    """Two outputs that are one file (by any name) are refused before
    anything is written; an existing file stays as it was."""
    os.makedirs(rig.path("calib"))
    with open(rig.path("calib/pose.json"), "w") as f:
        f.write('{"version": 2, "method": "robust", "beta2_deg": 0.0, "beta3_deg": 0.0}\n')
    rc, _o, err = run(rig, "boomsense", "sim", "--config", SIM, "--programme", "random", "--seed", "5",
                      "--duration", "6", "--out", rig.path("s"))
    check(rc == 0, f"sim: {err}")
    rec = rig.path("s/recording.tsv")
    impacts = os.path.join(REPO, "test", "live", "data", "impacts.json")
    shutil.copy(impacts, rig.path("calib/impacts.json"))
    old = "time_s,q2_deg,q3_deg\n1.000000,1.0000,2.0000\n"
    with open(rig.path("x.csv"), "w") as f:
        f.write(old)
    os.symlink(rig.path("x.csv"), rig.path("link.csv"))
    for a, e in (("x.csv", "x.csv"), ("x.csv", "./sub/../x.csv"), ("link.csv", "x.csv"), ("new.csv", "./new.csv")):
        os.makedirs(rig.path("sub"), exist_ok=True)
        rc, _o, err = run(rig, "boomsense", "replay", "--config", CRANE, "--calib", rig.path("calib"),
                          "--angles", a, "--impacts", e, rec)
        check(rc != 0, f"--angles {a} --impacts {e}: exit 0")
        line = one_line_error(err, "given as both --angles and --impacts", f"--angles {a} --impacts {e}")
        check("Success" not in line, line)
        check(open(rig.path("x.csv")).read() == old, f"--angles {a} --impacts {e}: x.csv was changed")
        check(not os.path.exists(rig.path("new.csv")), "new.csv was written")
        check(not [n for n in os.listdir(rig.dir) if ".tmp-" in n], "a temporary was left")
    # Distinct outputs still work.
    rc, _o, err = run(rig, "boomsense", "replay", "--config", CRANE, "--calib", rig.path("calib"),
                      "--angles", "a.csv", "--impacts", "e.csv", rec)
    check(rc == 0 and os.path.exists(rig.path("a.csv")) and os.path.exists(rig.path("e.csv")), f"replay: {err}")
    figure(f"same_output: --angles X --impacts X (also via ./sub/../X and a symlink): '{line}'")


# ---------------------------------------------------------------- item 3


def case_config_keys(rig):
    """Every table of every config rejects unknown keys and values that
    cannot work, one line FILE:LINE."""
    crane = open(CRANE).read()
    cases = [
        ("[can.outptu]\nsource_address = 0xB1\n", "unknown key 'can.outptu'"),
        ("[can.output]\nsourceaddress = 0xB1\n", "unknown key 'can.output.sourceaddress'"),
        ("[can.output.q2]\nscal = 1e-4\n", "unknown key 'can.output.q2.scal'"),
        ("[can.reference]\nsourceaddress = 0x80\n", "unknown key 'can.reference.sourceaddress'"),
        ("[can]\nbus = \"can0\"\n", "unknown key 'can.bus'"),
        ("[can.output]\npgn = 0xEE00\n", "network-management"),
        ("[can.output]\npgn = 0xEA00\n", "network-management"),
        ("[can.output]\npgn = 0xEB00\n", "network-management"),
        ("[can.output.q2]\nstart_byte = 3\n", "overlaps"),
        ("[can.output]\nsource_address = 0x80\n", "is the ECU's"),
    ]
    for extra, needle in cases:
        lines_before = crane.count("\n")
        path = rig.write("bad.toml", crane + extra)
        want_line = lines_before + 1 + (1 if "\n" in extra.split("\n", 1)[1] else 0)
        rc, _o, err = run(rig, "boomsense-client", "--count", "1", "--base-port", str(free_port_pair()),
                          "--config", path, "--calib", CALIB, "--can-out-log", rig.path("out.log"),
                          "--output", rig.path("rec"), "--duration-s", "1", "--no-command-channel", timeout=30)
        check(rc != 0, f"{extra!r}: exit 0")
        line = one_line_error("\n".join(ln for ln in err.splitlines() if ": error: " in ln), needle, repr(extra))
        m = re.search(r"bad\.toml:(\d+): ", line)
        check(m and int(m.group(1)) in (want_line - 1, want_line), f"{extra!r}: no FILE:LINE of the key: {line}")
        check(not os.path.exists(rig.path("out.log")), "a refused start left its CAN output")
        check(not [n for n in os.listdir(rig.dir) if n.startswith("rec_")], "a refused start left a recording")
    # The offline tools read the same tables.
    bad = rig.write("bad.toml", crane + "[can.reference.q2]\nscal = 1e-4\n")
    rc, _o, err = run(rig, "boomsense", "replay", "--config", bad, "--calib", CALIB, "--can", CRANE, CRANE)
    check(rc != 0, "replay took a bad [can.reference]")
    one_line_error(err, "unknown key 'can.reference.q2.scal'", "replay with a bad [can.reference]")
    # The server's config: a typo of command_address, and values that cannot work.
    server_cases = [
        ('comand_address = "127.0.0.1"\n', "unknown key 'comand_address': did you mean 'command_address'?"),
        ('command_address = "0.0.0.0x"\n', "command_address must be a dot-decimal IPv4 address"),
        ("max_connections = 0\n", "max_connections must be an integer 1..1024"),
        ("reopen_interval_s = 2\n", "reopen_interval_s must be a number in 0.001..0.5"),
        ("baud = 12345\n", "baud 12345 is not a standard rate"),
        ("[server]\nport = 5\n", "unknown key 'server'"),
    ]
    for text, needle in server_cases:
        path = rig.write("server.toml", "# server\n" + text)
        rc, _o, err = run(rig, "boomsense-server", "--config", path, "127.0.0.1", "50000", "/dev/null", "115200",
                          timeout=10)
        check(rc == 1, f"server config {text!r}: exit {rc}")
        one_line_error(err, f"server.toml:2: {needle}", f"server config {text!r}")
    # A good one: command_address is honoured (the channel is not on 0.0.0.0).
    link = rig.path("imu")
    rig.replayer("rep", link, "--forever", "--rate-hz", "100")
    rig.wait_for_path(link)
    port = free_port_pair()
    with open(rig.path("server.toml"), "w") as f:
        f.write(f'client_ip = "127.0.0.1"\nport = {port}\ndevice = "{link}"\nbaud = 115200\n'
                'command_address = "127.0.0.1"\n')
    rig.spawn("srv", [program(rig, "boomsense-server"), "--config", rig.path("server.toml")])
    rig.wait_for_text("srv", "command channel on TCP", 10)
    with socket.create_connection(("127.0.0.1", port + 1), timeout=5):
        pass
    try:
        socket.create_connection(("127.0.0.2", port + 1), timeout=2).close()
        raise Failure("command_address = 127.0.0.1, yet the channel answers on 127.0.0.2")
    except ConnectionRefusedError:
        pass
    figure(f"config_keys: {len(cases)} crane TOML cases and {len(server_cases)} server TOML cases refused with "
           f"FILE:LINE; command_address = \"127.0.0.1\" honoured (127.0.0.2 refused)")


# ---------------------------------------------------------------- item 4


def case_restart(rig):
    """Under a supervisor: a unit restarted with the same --can-out-log
    writes the next name (never over the last, never refused); a start that
    fails leaves nothing behind."""
    can_out = rig.path("pose-can.log")
    names = []
    for run_no in range(3):
        rc, _o, err = run(rig, "boomsense-client", "--count", "1", "--base-port", str(free_port_pair()),
                          "--config", CRANE, "--calib", CALIB, "--can-out-log", can_out, "--output",
                          rig.path("rec"), "--duration-s", "0.5", "--no-command-channel", timeout=30)
        check(rc == 0, f"start {run_no + 1} with an existing --can-out-log: exit {rc}: {err[-400:]}")
        m = re.search(r"to candump stream (\S+)", err)
        check(m, f"start {run_no + 1}: the CAN output's file is not named: {err[-400:]}")
        names.append(os.path.basename(m.group(1)))
    check(names == ["pose-can.log", "pose-can-1.log", "pose-can-2.log"], f"CAN output files {names}")
    check(all(open(rig.path(n)).read().startswith("(") for n in names), "an output was overwritten or empty")
    recs = sorted(n for n in os.listdir(rig.dir) if n.startswith("rec_"))
    check(len(recs) == 3, f"recordings {recs}")
    # Starts that fail, at each step after files were made: nothing left.
    busy_http = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    busy_http.bind(("127.0.0.1", 0))
    busy_http.listen(1)
    busy_udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy_udp.bind(("0.0.0.0", 0))
    udp_port = busy_udp.getsockname()[1]
    before = set(os.listdir(rig.dir))
    for what, args, calib in (
            ("the page's port in use", ["--count", "1", "--base-port", str(free_port_pair()),
                                        "--http", str(busy_http.getsockname()[1])], CALIB),
            ("the UDP port in use", ["--server", "127.0.0.1", str(udp_port)], CALIB),
            ("a missing calibration", ["--count", "1", "--base-port", str(free_port_pair())], rig.path("none"))):
        rc, _o, err = run(rig, "boomsense-client", *args, "--config", CRANE, "--calib", calib, "--can-out-log",
                          rig.path("new-can.log"), "--output", rig.path("failed"), "--duration-s", "1",
                          "--no-command-channel", timeout=30)
        check(rc != 0, f"{what}: exit 0")
        left = sorted(set(os.listdir(rig.dir)) - before)
        check(not left, f"{what}: a failed start left {left}")
    busy_http.close()
    busy_udp.close()
    figure(f"restart: three starts with --can-out-log pose-can.log wrote {', '.join(names)}; failed starts "
           f"(page port, UDP port, calibration) left nothing")


# ---------------------------------------------------------------- item 5


def case_forged_burst(rig):
    """GIVEN a client recording a server's 1 kHz session, WHEN a burst of
    datagrams of a new session (or of the live one far ahead) arrives from
    the server's address while the real session goes on, THEN none of it is
    recorded (counted suspect) and every real frame is; a real restart (the
    old session silent, the new one at 1 kHz) is recorded whole."""
    port = free_port_pair()
    client = rig.client("client", "--server", "127.0.0.1", str(port), "--output", rig.path("rec"),
                        "--no-command-channel", stdin=subprocess.PIPE)
    rig.wait_for_text("client", "receiving from 1 server(s)", 20)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    real, forged, session = 0x0A0A0A, 0x0F0F0F, 0x1234ABCD

    def send(sess, seqs, serial, paced=True):
        for i, q in enumerate(seqs):
            s.sendto(datagram(sess, q, encode_frame(serial, usec=q & 0xFFFFFFFF), 1_700_000_000_000_000 + q),
                     ("127.0.0.1", port))
            if paced and i % 10 == 9:
                time.sleep(0.01)

    send(session, range(0, 300), real)
    send(0x66666666, range(0, 5), forged, paced=False)         # a forged session in one burst
    send(session, range(300, 600), real)
    send(session, range(1_000_600, 1_000_605), forged, paced=False)  # the live session far ahead, one burst
    send(session, range(600, 900), real)
    time.sleep(0.3)  # the real server stops ...
    send(0x77777777, range(0, 300), real)                       # ... and restarts
    s.close()
    time.sleep(0.3)
    client.stdin.write(b"quit\n")
    client.stdin.flush()
    check(client.wait(timeout=scaled(10)) == 0, "client exit")
    rows = read_recording(only_file(rig.dir, "rec_"))
    serials = {f[7] for f, _s, _r in rows}
    check(forged not in serials, "a forged frame was recorded")
    usecs = [f[8] for f, _s, _r in rows]
    want = list(range(0, 900)) + list(range(0, 300))
    check(usecs == want, f"recorded {len(usecs)} rows, want {len(want)}")
    m = re.search(r"lost (\d+), duplicates \d+, foreign \d+, bad \d+, suspect (\d+)", rig.stderr_of("client"))
    check(m and int(m.group(1)) == 0 and int(m.group(2)) == 10, f"stop line: {m and m.group(0)}")
    figure(f"forged_burst: bursts of 5 datagrams (a new session; the live one 1e6 ahead) while the real run goes "
           f"on: none recorded, 10 suspect, 0 lost; the real restart's 300 frames recorded")


# ---------------------------------------------------------------- item 6


def case_mqtt_options(rig):
    """Bad MQTT options: one line naming what and why, exit 2."""
    base = ["--count", "1", "--base-port", str(free_port_pair()), "--config", CRANE, "--calib", CALIB]
    pw = rig.path("pw")
    with open(pw, "w") as f:
        f.write("secret\n")
    cases = [
        (["--mqtt", "mqtt://::1"], "IPv6 address goes in brackets"),
        (["--mqtt", "mqtt:// h"], "host name"),
        (["--mqtt", "mqtt://h\tx:1883"], "host name"),
        (["--mqtt", "mqtt://[::1"], "unclosed"),
        (["--mqtt", "mqtt://[h]:1883"], "IPv6 address"),
        (["--mqtt", "mqtt://127.0.0.1", "--mqtt-password-file", pw], "--mqtt-user"),
        (["--mqtt", "mqtts://127.0.0.1", "--mqtt-cafile", rig.path("missing-ca.pem")],
         "missing-ca.pem: cannot read: No such file or directory"),
        (["--mqtt", "mqtts://127.0.0.1", "--mqtt-cert", pw], "--mqtt-key"),
        (["--mqtt", "mqtt://127.0.0.1", "--mqtt-cafile", pw], "mqtts://"),
        (["--mqtt-user", "x"], "needs --mqtt"),
    ]
    for extra, needle in cases:
        rc, _o, err = run(rig, "boomsense-client", *base, *extra, timeout=20)
        check(rc == 2, f"{extra}: exit {rc}, want 2 ({err[-300:]!r})")
        one_line_error(err, needle, " ".join(extra))
    # Accepted: bracketed IPv6 (nothing listens there: said once, clean).
    p = rig.client("client", *base, "--mqtt", f"mqtt://127.0.0.1:{free_port_pair() + 1}", "--duration-s",
                   str(scaled(3)), "--no-command-channel")
    check(p.wait(timeout=scaled(20)) == 0, "client exit")
    said = log_lines(rig, "client", "MQTT broker")
    check(len(said) == 1 and "Connection refused;" in said[0] and ".;" not in said[0], f"said: {said}")
    rc, _o, err = run(rig, "boomsense-client", *base, "--mqtt", "mqtt://[::1]:1", "--duration-s", "0.5",
                      "--no-command-channel", timeout=20)
    check(rc == 0 and "mqtt://[::1]:1" in err, f"mqtt://[::1]:1: exit {rc}: {err[-300:]!r}")
    figure(f"mqtt_options: {len(cases)} bad option sets exit 2 with one line; a refused broker reads: "
           f"'{said[0].split(': ', 2)[-1][:90]}'")


def case_mqtt_takeover(rig):
    """GIVEN a real mosquitto, WHEN two clients publish with one crane id
    (one client id), THEN each says once that another client has its id, and
    the pair backs off instead of taking the connection from each other
    many times a second."""
    port = free_port_pair() + 1
    conf = rig.path("mosquitto.conf")
    with open(conf, "w") as f:
        f.write(f"user {getpass.getuser()}\nlistener {port} 127.0.0.1\nallow_anonymous true\n")
    broker = rig.spawn("broker", [tool("mosquitto"), "-c", conf])
    wait_until(lambda: "Opening ipv4 listen socket" in rig.stderr_of("broker"), 10, "mosquitto did not start", 0.05)
    sub = rig.spawn("sub", [tool("mosquitto_sub"), "-h", "127.0.0.1", "-p", str(port), "-t", "boomsense/twin/status",
                            "-F", "%U %p"])
    time.sleep(0.5)
    window = 12.0
    clients = []
    for i in range(2):
        clients.append(rig.client(f"client{i}", "--count", "1", "--base-port", str(free_port_pair()),
                                  "--config", CRANE, "--calib", CALIB, "--mqtt", f"mqtt://127.0.0.1:{port}",
                                  "--crane-id", "twin", "--duration-s", str(window), "--no-command-channel"))
        time.sleep(0.5)
    for c in clients:
        check(c.wait(timeout=window + scaled(20)) == 0, "client exit")
    sub.send_signal(signal.SIGTERM)
    sub.wait(timeout=5)
    onlines = open(rig.path("sub.out")).read().count(" online")
    said = [len(log_lines(rig, f"client{i}", "same client id")) for i in range(2)]
    check(sum(said) >= 1 and max(said) == 1, f"the takeover said {said} times (once each at most, at least once)")
    lines = [len(log_lines(rig, f"client{i}", "MQTT")) for i in range(2)]
    check(max(lines) <= 8, f"MQTT log lines per client: {lines}")
    check(onlines <= 20, f"{onlines} connections in {window:.0f} s: the pair does not back off")
    figure(f"mqtt_takeover: two clients with one crane id for {window:.0f} s: {onlines} connections (status "
           f"'online'), the takeover said {said}, MQTT log lines {lines}")
    broker.send_signal(signal.SIGTERM)


# ---------------------------------------------------------------- item 7


def http_exchange(port, request, timeout_s=3.0):
    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as s:
        s.sendall(request)
        data = b""
        try:
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    break
                data += chunk
        except socket.timeout:
            raise Failure(f"{request!r}: no complete answer within {timeout_s} s (got {data[:80]!r})")
        return data


def case_http(rig):
    """The page server: 405 says Allow, HEAD answers the header only, a
    request whose lines end in a bare LF is answered at once."""
    client = rig.client("client", "--count", "1", "--base-port", str(free_port_pair()), "--config", CRANE,
                        "--calib", CALIB, "--http", "0", "--no-command-channel", stdin=subprocess.PIPE)
    page = int(re.search(r"live page on http://127\.0\.0\.1:(\d+)/",
                         wait_until(lambda: "live page on" in rig.stderr_of("client") and rig.stderr_of("client"),
                                    20, "no page", 0.05)).group(1))
    r = http_exchange(page, b"POST /state HTTP/1.1\r\nHost: x\r\n\r\n")
    check(r.startswith(b"HTTP/1.1 405") and b"\r\nAllow: GET, HEAD\r\n" in r, f"POST: {r[:200]!r}")
    for target in (b"/", b"/state", b"/metrics", b"/events", b"/nope"):
        get = http_exchange(page, b"GET " + target + b" HTTP/1.1\r\n\r\n") if target != b"/events" else None
        head = http_exchange(page, b"HEAD " + target + b" HTTP/1.1\r\n\r\n")
        status = head.split(b"\r\n", 1)[0]
        check(head.endswith(b"\r\n\r\n"), f"HEAD {target}: a body was sent: {head[-60:]!r}")
        if get is not None:
            check(get.split(b"\r\n", 1)[0] == status, f"HEAD {target}: {status!r}, GET gave {get[:20]!r}")
    r = http_exchange(page, b"GET /state HTTP/1.0\n\n")
    check(r.startswith(b"HTTP/1.1 200") and r.split(b"\r\n\r\n", 1)[1].startswith(b"{"), f"bare LF: {r[:120]!r}")
    r = http_exchange(page, b"GET / HTTP/1.0\nHost: x\n\n")
    check(r.startswith(b"HTTP/1.1 200"), f"bare LF with a header field: {r[:60]!r}")
    client.stdin.write(b"quit\n")
    client.stdin.flush()
    check(client.wait(timeout=scaled(10)) == 0, "client exit")
    figure("http: 405 with 'Allow: GET, HEAD'; HEAD on /, /state, /metrics, /events, 404: the header only; "
           "'GET /state HTTP/1.0\\n\\n' answered at once")


def case_messages(rig):
    """Bad inputs say what and where in one line; errors of an input or an
    output while running are said (once), never silent."""
    os.makedirs(rig.path("dir"))
    rc, _o, err = run(rig, "boomsense-client", "--servers", rig.path("dir"), timeout=10)
    check(rc == 1, f"--servers DIR: exit {rc}")
    one_line_error(err, "dir: is a directory", "--servers DIR")
    with open(rig.path("servers.txt"), "w") as f:
        f.write("127.0.0.1 50000\n" + "x" * 3_000_000 + " 1 2\n")
    rc, _o, err = run(rig, "boomsense-client", "--servers", rig.path("servers.txt"), timeout=10)
    line = one_line_error(err, "servers.txt:2: expected 'IP PORT'", "a 3 MB servers line")
    check(len(line) < 400, f"the 3 MB line is echoed: {len(line)} bytes")
    rc, _o, err = run(rig, "boomsense", "flash", "--all", rig.path("dir"), timeout=10)
    check(rc == 1, f"flash --all DIR: exit {rc}")
    one_line_error(err, "dir: is a directory", "flash --all DIR")
    # While running: a --can-log of garbage, a CAN output that cannot be written.
    garbage = rig.path("garbage.log")
    with open(garbage, "w") as f:
        f.write("(1700000000.000000) can0 0CFF1080#0000000000000000\nthis is not candump\n" * 3)
    rc, _o, err = run(rig, "boomsense-client", "--count", "1", "--base-port", str(free_port_pair()), "--config",
                      CRANE, "--calib", CALIB, "--can-log", garbage, "--can-out-log", "/dev/full",
                      "--duration-s", str(scaled(2)), "--no-command-channel", timeout=30)
    check(rc == 0, f"client with a garbage --can-log and /dev/full: exit {rc}: {err[-400:]}")
    bad = [ln for ln in err.splitlines() if "--can-log" in ln and "warning" in ln]
    check(len(bad) == 1 and "garbage.log:2:" in bad[0], f"the garbage --can-log is not said once: {bad}")
    full = [ln for ln in err.splitlines() if "CAN output" in ln and ": error: " in ln]
    check(len(full) == 1 and "/dev/full" in full[0] and "No space left on device" in full[0],
          f"the CAN output's write error is not said once: {full}")
    check(re.search(r"CAN reference: \d+ frames, \d+ reference messages, \d+ other, 3 bad lines", err),
          f"the bad lines are not counted at the end: {err[-500:]}")
    figure(f"messages: --servers DIR and flash --all DIR: 'is a directory'; a 3 MB servers line: {len(line)} "
           f"bytes of message; garbage --can-log said once ('{bad[0].split(': ', 2)[-1][:70]}...'); /dev/full "
           f"said once")


# ---------------------------------------------------------------- item 8


def case_attitude_range(rig):
    """Readings beyond the stated full scale: warned once, naming the ranges
    to pass; in range (or with the right ranges given): nothing."""
    path = rig.path("broad.csv")
    with open(path, "w") as f:
        f.write("t,gx,gy,gz,ax,ay,az\n")
        for i in range(2000):
            t = i * 0.01
            burst = 700 <= i < 720
            gz = 15.0 if burst else 0.1   # rad/s: 860 deg/s
            ax = 110.0 if burst else 0.0  # m/s^2: 11.2 g
            f.write(f"{t:.2f},0.0,0.0,{gz},{ax},0.0,9.81\n")
    rc, out, err = run(rig, "boomsense", "attitude", path)
    check(rc == 0 and out.startswith("t,ux,uy,uz"), f"attitude: exit {rc}: {err[-300:]}")
    warn = [ln for ln in err.splitlines() if "beyond the stated full scale" in ln]
    check(len(warn) == 1 and "--gyro-range-dps 1000" in warn[0] and "--accel-range-g 16" in warn[0],
          f"the range is not named once: {err!r}")
    rc, _o, err2 = run(rig, "boomsense", "attitude", "--gyro-range-dps", "1000", "--accel-range-g", "16", path)
    check(rc == 0 and "beyond" not in err2 and "clipped" not in err2, f"with the right ranges: {err2!r}")
    with open(rig.path("calm.csv"), "w") as f:
        f.write("t,gx,gy,gz,ax,ay,az\n" + "".join(f"{i * 0.01:.2f},0,0,0.1,0,0,9.81\n" for i in range(500)))
    rc, _o, err3 = run(rig, "boomsense", "attitude", rig.path("calm.csv"))
    check(rc == 0 and not err3.strip(), f"in range: {err3!r}")
    figure(f"attitude_range: '{warn[0].split(': ', 3)[-1][:160]}'")


CASES = cases_in(globals())  # every case_NAME function, as NAME

if __name__ == "__main__":
    sys.exit(main(CASES))
