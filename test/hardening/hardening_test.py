#!/usr/bin/env python3
"""Regression tests of the hardening issue (14), with real processes, real
loopback sockets and real files: each case is one class of failure that used
to pass silently. Usage: hardening_test.py BINDIR CASE."""

import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from harness import (Failure, cases_in, check, datagram, encode_frame, free_port_pair, main, only_file,  # noqa
                     read_recording, recv_all)


def send_run(sock, port, session, seqs, serial, pause_every=50, pause_s=0.005):
    for i, q in enumerate(seqs):
        sock.sendto(datagram(session, q, encode_frame(serial, usec=q & 0xFFFFFFFF), 1_700_000_000_000_000 + q),
                    ("127.0.0.1", port))
        if i % pause_every == pause_every - 1:
            time.sleep(pause_s)


def quit_client(rig, proc):
    try:
        proc.stdin.write(b"quit\n")
        proc.stdin.flush()
    except BrokenPipeError:
        pass  # it exited already (e.g. killed by SIGXFSZ): its exit status tells
    try:
        return proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise Failure("client did not exit on quit")


def recording_client(rig):
    """A client recording the one server it expects on a free port, and a UDP
    socket to play that server from: (port, client, socket)."""
    port = free_port_pair()
    client = rig.client("client", "--server", "127.0.0.1", str(port), "--output", rig.path("rec"),
                        "--no-command-channel", stdin=subprocess.PIPE)
    rig.wait_for_text("client", "receiving from 1 server(s)")
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    return port, client, s


def case_capture(rig):
    """GIVEN a client recording a server's session, WHEN one datagram from the
    server's address carries the live session and a sequence 1 000 000 ahead,
    THEN the recording goes on (every real frame recorded, the forged one
    not, counted as suspect) and exit is 0; a real restart (new session) and a
    real outage of 5000 frames resync with no frame of the new run lost."""
    port, client, s = recording_client(rig)
    session, real, forged = 0x1234ABCD, 0x0A0A0A, 0x0F0F0F
    send_run(s, port, session, range(0, 200), real)
    send_run(s, port, session, [1_000_199], forged)
    send_run(s, port, session, range(200, 400), real)
    # A new session and a jump prove themselves over 0.1 s (issue 24): sent
    # at about 1 kHz, as a server does (a burst would be held, not taken).
    send_run(s, port, 0x77777777, range(0, 100), real, 10, 0.015)      # the server restarted
    send_run(s, port, 0x77777777, range(5100, 5200), real, 10, 0.015)  # an outage of 5000 frames
    s.close()
    time.sleep(0.3)
    rc = quit_client(rig, client)
    check(rc == 0, f"client exit {rc}")
    rows = read_recording(only_file(rig.dir, "rec_"))
    serials = [f[7] for f, _s, _r in rows]
    check(forged not in serials, "the forged datagram was recorded")
    usecs = [f[8] for f, _s, _r in rows]
    want = list(range(0, 400)) + list(range(0, 100)) + list(range(5100, 5200))
    check(usecs == want, f"recorded {len(usecs)} rows, want {len(want)}; first difference at "
          f"{next((i for i, (a, b) in enumerate(zip(usecs, want)) if a != b), min(len(usecs), len(want)))}")
    err = rig.stderr_of("client")
    check("suspect 1" in err and "lost 5000" in err, f"stop line does not count 1 suspect, 5000 lost:\n{err}")


def case_client_write_error(rig):
    """GIVEN a client under a 4 KiB file size limit, WHEN the recording outgrows
    it, THEN the error is one line naming the file, the file ends in whole
    lines, the stop line counts only the rows the file holds, and the exit is
    non-zero."""
    port = free_port_pair()
    lim = 4096

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (lim, lim))

    err = open(rig.path("client.err"), "wb")
    client = subprocess.Popen([os.path.join(rig.bindir, "boomsense-client"), "--server", "127.0.0.1", str(port),
                               "--output", rig.path("rec"), "--no-command-channel", "--no-status"],
                              stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=err, preexec_fn=limit)
    client.tag = "client"
    rig.procs.append(client)
    rig.wait_for_text("client", "receiving from 1 server(s)")
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    send_run(s, port, 1, range(0, 300), 0x0A0A0A)
    s.close()
    time.sleep(0.5)
    rc = quit_client(rig, client)
    check(rc not in (0, -25), f"client exit {rc} (0: the error is ignored; -25: killed by SIGXFSZ)")
    path = only_file(rig.dir, "rec_")
    data = open(path, "rb").read()
    check(0 < len(data) <= lim and data.endswith(b"\n"), f"{len(data)} bytes, last {data[-20:]!r}")
    rows = read_recording(path)
    text = rig.stderr_of("client")
    errors = [ln for ln in text.splitlines() if "write failed" in ln]
    check(len(errors) == 1 and path in errors[0] and "too large" in errors[0], f"write error lines: {errors}")
    check(f"stopped: {len(rows)} frames recorded" in text, f"stop line claims other than {len(rows)} rows:\n{text}")
    check("recording incomplete" in text, f"no 'recording incomplete' line:\n{text}")



REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CRANE = os.path.join(REPO, "config", "crane.toml")
SIM = os.path.join(REPO, "config", "sim.toml")
POSE_JSON = '{"version": 2, "method": "robust", "beta2_deg": 0.0, "beta3_deg": 0.0}\n'


def tool(rig, *args, fsize=None, timeout=120):
    """Runs `boomsense ARGS`: (exit status, stdout, stderr)."""
    def limit():
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    program = os.path.join(os.path.abspath(rig.bindir), "boomsense")
    p = subprocess.run([program, *args], capture_output=True, timeout=timeout, preexec_fn=limit, cwd=rig.dir)
    return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")


def one_error(err, needle, what):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    check(len(lines) == 1 and needle in lines[0], f"{what}: stderr {err!r}, want one line with {needle!r}")
    check("json.exception" not in err and "basic_filebuf" not in err, f"{what}: library internals: {err!r}")


def errors_only(err):
    """stderr without the warning lines (a short session warns of what it lacks)."""
    return "\n".join(ln for ln in err.splitlines() if ": warning: " not in ln)


def session(rig):
    """A short simulated session (recording + CAN log; a 60 s calibration
    drive: motions and the rests between them that calib pose needs) and a
    calibration directory with a hand-made pose.json: enough for replay
    --angles."""
    rc, _o, err = tool(rig, "sim", "--config", SIM, "--programme", "drive", "--seed", "5", "--duration", "60",
                       "--out", rig.path("s"))
    check(rc == 0, f"sim: {err}")
    os.makedirs(rig.path("calib"))
    with open(rig.path("calib/pose.json"), "w") as f:
        f.write(POSE_JSON)
    return rig.path("s/recording.tsv"), rig.path("s/can.log"), rig.path("calib")


def leftovers(directory):
    return [n for n in os.listdir(directory) if ".tmp-" in n]


def case_outputs(rig):
    """Every file output is written to a temporary, checked and renamed: a
    write error (a full device, a file size limit) is one line and a non-zero
    exit, and leaves an existing output (a calibration included) intact."""
    rec, can, calib = session(rig)
    rc, _o, err = tool(rig, "replay", "--config", CRANE, "--calib", calib, "--angles", "/dev/full", rec)
    check(rc != 0, "replay --angles /dev/full exited 0")
    one_error(errors_only(err), "/dev/full: write failed: No space left on device", "replay --angles /dev/full")
    check(os.path.exists("/dev/full") and not os.path.isfile("/dev/full"), "/dev/full was replaced")
    old = "time_s,q2_deg,q3_deg\n1.000000,1.0000,2.0000\n"
    with open(rig.path("a.csv"), "w") as f:
        f.write(old)
    rc, _o, err = tool(rig, "replay", "--config", CRANE, "--calib", calib, "--angles", rig.path("a.csv"), rec,
                       fsize=4096)
    check(rc != 0, "replay under a 4 KiB file size limit exited 0")
    one_error(errors_only(err), "a.csv: write failed: File too large",
              "replay --angles under RLIMIT_FSIZE")
    check(open(rig.path("a.csv")).read() == old, "the old A.csv was changed by a failed replay")
    check(not leftovers(rig.dir), f"temporaries left: {leftovers(rig.dir)}")
    # A calibration whose write fails: the one in place stays, exit non-zero.
    rc, _o, err = tool(rig, "calib", "pose", "--config", CRANE, "--calib", calib, "--can", can, rec, fsize=64)
    check(rc != 0, "calib pose whose write failed exited 0")
    one_error(errors_only(err), "pose.json: write failed: File too large",
              "calib pose under RLIMIT_FSIZE")
    check(open(rig.path("calib/pose.json")).read() == POSE_JSON, "calib pose destroyed the existing pose.json")
    check(not leftovers(calib), f"temporaries left: {leftovers(calib)}")
    # A report whose files cannot be written.
    with open(rig.path("e.csv"), "w") as f:
        f.write("time_s,primary_unit,span,position,magnitude_ms2\n1000.51,2,2,0.6,40\n")
    with open(rig.path("ref.csv"), "w") as f:
        f.write("time_s,span,position\n1000.5,2,0.5\n")
    rc, _o, err = tool(rig, "report", "--out", rig.path("r"), "--impacts", rig.path("e.csv"), "--impact-reference",
                       rig.path("ref.csv"), fsize=200)
    check(rc != 0, "report whose files cannot be written exited 0")
    one_error(err, "write failed: File too large", "report under RLIMIT_FSIZE")
    check(not leftovers(rig.path("r")), f"temporaries left: {leftovers(rig.path('r'))}")
    # The simulator: its files are created new, whole or not at all.
    rc, _o, err = tool(rig, "sim", "--config", SIM, "--programme", "random", "--seed", "5", "--duration", "6",
                       "--out", rig.path("s2"), fsize=100_000)
    check(rc != 0, "sim under a file size limit exited 0")
    one_error(err, "write failed: File too large", "sim under RLIMIT_FSIZE")
    check(not os.path.exists(rig.path("s2/recording.tsv")), "sim left a truncated recording.tsv")
    check(not leftovers(rig.path("s2")), f"temporaries left: {leftovers(rig.path('s2'))}")


def case_inputs(rig):
    """Every output is checked against every input, calibration files
    included, before anything is written."""
    rec, _can, calib = session(rig)
    crane = rig.path("crane.toml")
    shutil.copy(CRANE, crane)
    pose = os.path.join(calib, "pose.json")
    for args, victim in [
        (["replay", "--config", crane, "--calib", calib, "--angles", pose, rec], pose),
        (["replay", "--config", crane, "--calib", calib, "--angles", crane, rec], crane),
        (["calib", "pose", "--config", crane, "--calib", calib, "--can", pose, pose], pose),
    ]:
        before = open(victim, "rb").read()
        rc, _o, err = tool(rig, *args)
        check(rc != 0, f"{args}: exited 0")
        one_error(err, f"{victim}: is an input of this command; refusing to overwrite it", " ".join(args[:2]))
        check(open(victim, "rb").read() == before, f"{victim} was changed")
        check(not leftovers(calib) and not leftovers(rig.dir), "a temporary was left")


def case_send_time(rig):
    """A frame whose server stamp is -1 us is not written (counted bad): the
    recording the client writes is one every offline tool reads."""
    port, client, s = recording_client(rig)
    unit3 = 1193048
    s.sendto(datagram(9, 0, encode_frame(unit3, usec=1000), 1_700_000_000_000_000), ("127.0.0.1", port))
    s.sendto(datagram(9, 1, encode_frame(unit3, usec=2000), -1), ("127.0.0.1", port))
    s.sendto(datagram(9, 2, encode_frame(unit3, usec=3000), 1_700_000_000_002_000), ("127.0.0.1", port))
    s.close()
    time.sleep(0.3)
    check(quit_client(rig, client) == 0, "client exit")
    path = only_file(rig.dir, "rec_")
    rows = read_recording(path)
    check([f[8] for f, _s, _r in rows] == [1000, 3000], f"rows {rows}")
    check("bad 1" in rig.stderr_of("client"), f"the bad stamp is not counted:\n{rig.stderr_of('client')}")
    os.makedirs(rig.path("calib"))
    rc, out, err = tool(rig, "replay", "--config", CRANE, "--calib", rig.path("calib"), path)
    check(rc == 0 and "replay: 2 frames" in out, f"replay refuses the client's recording: {rc} {out} {err}")


def case_dropped(rig):
    """Rows an offline tool cannot use are counted and reported, never
    dropped without a word: a recording whose second half steps back 1000 s,
    a CAN log with malformed lines."""
    rec, can, calib = session(rig)
    lines = open(rec).read().splitlines(keepends=True)
    rows = [i for i, ln in enumerate(lines) if not ln.startswith("#")]
    half = rows[len(rows) // 2]
    out = []
    for i, ln in enumerate(lines):
        if i >= half and not ln.startswith("#"):
            c = ln.rstrip("\n").split("\t")
            c[10] = str(int(c[10]) - 1000)
            ln = "\t".join(c) + "\n"
        out.append(ln)
    stepped = rig.path("stepped.tsv")
    with open(stepped, "w") as f:
        f.writelines(out)
    rc, _o, err = tool(rig, "replay", "--config", CRANE, "--calib", calib, "--angles", rig.path("a.csv"), stepped)
    warn = [ln for ln in err.splitlines() if "warning" in ln and "frames not used" in ln]
    check(len(warn) == 1 and "receive time went back" in warn[0], f"no warning with counts: rc {rc}, {err!r}")
    n = int(warn[0].split("frames not used")[0].split("warning: ")[1].split(": ")[1].split(" of ")[0])
    check(n > len(rows) // 4, f"only {n} of {len(rows)} counted as not used: {warn[0]}")
    # The calibrations replay through the same pipeline and say so too.
    calib2 = rig.path("calib2")
    shutil.copytree(calib, calib2)
    rc, _o, err = tool(rig, "calib", "pose", "--config", CRANE, "--calib", calib2, "--can", can, stepped)
    warn = [ln for ln in err.splitlines() if ln.startswith("calib pose: warning") and "frames not used" in ln]
    check(len(warn) == 1 and "receive time went back" in warn[0], f"calib pose: no warning with counts: rc {rc}, {err!r}")
    bad_can = rig.path("bad.log")
    with open(can) as f, open(bad_can, "w") as g:
        for i, ln in enumerate(f):
            g.write(ln)
            if i % 10 == 0:
                g.write("garbage line\n")
    rc, _o, err = tool(rig, "replay", "--config", CRANE, "--calib", calib, "--can", bad_can, rec)
    check(rc == 0, f"replay with a damaged CAN log: {err}")
    warn = [ln for ln in err.splitlines() if "malformed lines skipped" in ln]
    check(len(warn) == 1 and bad_can + ":1:" in warn[0] or (len(warn) == 1 and "bad.log:2:" in warn[0]),
          f"CAN log bad lines not reported: {err!r}")


def case_numeric(rig):
    """Numeric options: non-finite, negative and absurd values refused in the
    command line, one line, exit 2, for every program."""
    for prog, args, needle in [
        ("boomsense", ["sim", "--duration", "inf"], "--duration"),
        ("boomsense", ["sim", "--duration", "nan"], "--duration"),
        ("boomsense", ["sim", "--duration", "-5"], "--duration"),
        ("boomsense", ["sim", "--live", "--speed", "nan"], "--speed"),
        ("boomsense", ["calib", "pose", "--settle", "nan"], "--settle"),
        ("boomsense", ["calib", "impacts", "--tolerance", "inf"], "--tolerance"),
        ("boomsense", ["report", "--out", "x", "--tolerance-ms", "-1"], "--tolerance-ms"),
        ("boomsense", ["attitude", "--gyro-range-dps", "nan", "x.csv"], "--gyro-range-dps"),
        ("boomsense", ["calib", "imu", "--jobs", "-1"], "--jobs"),
        ("boomsense-client", ["--server", "127.0.0.1", "50000", "--duration-s", "nan"], "--duration-s"),
        ("boomsense-client", ["--server", "127.0.0.1", "50000", "--ping-interval-s", "inf"], "--ping-interval-s"),
        ("boomsense-server", ["127.0.0.1", "50000", "/dev/null", "115200", "--reopen-interval-s", "inf"],
         "--reopen-interval-s"),
        ("boomsense-server", ["127.0.0.1", "50000", "/dev/null", "115200", "--max-connections", "1e9"],
         "--max-connections"),
    ]:
        program = os.path.join(os.path.abspath(rig.bindir), prog)
        p = subprocess.run([program, *args], capture_output=True, timeout=10, cwd=rig.dir)
        err = p.stderr.decode(errors="replace")
        lines = [ln for ln in err.splitlines() if ln.strip()]
        check(p.returncode == 2, f"{prog} {args}: exit {p.returncode}, want 2 ({err!r})")
        check(len(lines) == 1 and needle in lines[0] and "finite number" in lines[0],
              f"{prog} {args}: stderr {err!r}")


def case_devices(rig):
    """The server's device must be a terminal, opened by one server only;
    idle command connections are closed after the idle timeout."""
    server = os.path.join(rig.bindir, "boomsense-server")
    plain = rig.path("plain")
    with open(plain, "wb") as f:
        f.write(b"\x0d" * 100)
    for device in ["/dev/null", plain]:
        try:
            p = subprocess.run([server, "127.0.0.1", "50000", device, "115200"], capture_output=True, timeout=5)
        except subprocess.TimeoutExpired:
            raise Failure(f"server on {device} still running after 5 s (it takes it as a unit)")
        err = p.stderr.decode(errors="replace")
        check(p.returncode != 0, f"server on {device} exited {p.returncode}")
        one_error(err, f"{device}: not a terminal", f"server on {device}")
    link = rig.path("imu")
    rig.replayer("rep", link, "--forever", "--rate-hz", "100")
    rig.wait_for_path(link)
    port = free_port_pair()
    first = rig.server("srv1", port, link, "--idle-timeout-s", "0.5")
    rig.wait_for_text("srv1", "command channel on TCP")
    port2 = free_port_pair()
    try:
        p = subprocess.run([server, "127.0.0.1", str(port2), link, "115200"], capture_output=True, timeout=5)
    except subprocess.TimeoutExpired:
        raise Failure("a second server opened the same tty and kept running")
    err = p.stderr.decode(errors="replace")
    check(p.returncode != 0, "a second server opened the same tty")
    one_error(err, "in use by another process", "second server on one tty")
    idle = socket.create_connection(("127.0.0.1", port + 1), timeout=5)
    busy = socket.create_connection(("127.0.0.1", port + 1), timeout=5)
    end = time.monotonic() + 1.5
    got = b""
    while time.monotonic() < end:
        busy.sendall(b"ping\n")
        got += busy.recv(100)
        time.sleep(0.2)
    check(got.count(b"pong") >= 5, f"the busy connection was not served: {got!r}")
    idle.settimeout(2)
    data = recv_all(idle, 100)
    check(data == b"error: idle too long; closing\n", f"the idle connection got {data!r}")
    busy.sendall(b"ping\n")
    check(busy.recv(100) == b"pong\n", "the busy connection was closed too")
    idle.close()
    busy.close()
    rc, _ = rig.stop(first, signal.SIGTERM)
    check(rc == 0, f"server exit {rc}")
    p = subprocess.run([server, "127.0.0.1", "50000", link, "115200", "--idle-timeout-s", "inf"], capture_output=True,
                       timeout=5)
    err = p.stderr.decode(errors="replace")
    check(p.returncode == 2 and "--idle-timeout-s" in err and "finite number" in err,
          f"--idle-timeout-s inf: {err!r}")


def case_messages(rig):
    """Broken inputs get one line FILE: reason, without the libraries'
    internal texts."""
    rec, _can, calib = session(rig)
    for content, needle in [
        ("[1, 2]\n", "pose.json:1: not a JSON object"),
        ('{"version": 2, "method": "robust", "beta2_deg": "x", "beta3_deg": 0}\n', "pose.json: type must be number"),
        ('{"version": "two"}\n', "pose.json: version must be an integer"),
    ]:
        with open(os.path.join(calib, "pose.json"), "w") as f:
            f.write(content)
        rc, _o, err = tool(rig, "replay", "--config", CRANE, "--calib", calib, "--angles", rig.path("a.csv"), rec)
        check(rc == 1, f"bad pose.json {content!r}: exit {rc}")
        one_error(err, needle, f"pose.json {content!r}")
    os.makedirs(rig.path("dir.csv"))
    with open(rig.path("ref.csv"), "w") as f:
        f.write("time_s,span,position\n1000.5,2,0.5\n")
    rc, _o, err = tool(rig, "report", "--out", rig.path("r"), "--impacts", rig.path("ref.csv"), "--impact-reference",
                       rig.path("dir.csv"))
    check(rc != 0, "a directory as input: exit 0")
    check(len([ln for ln in err.splitlines() if ln.strip()]) == 1 and "dir.csv" in err, f"directory input: {err!r}")
    check("basic_filebuf" not in err and "json.exception" not in err, f"directory input: {err!r}")


CASES = cases_in(globals())  # every case_NAME function, as NAME

if __name__ == "__main__":
    sys.exit(main(CASES))
