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
from harness import Failure, check, datagram, encode_frame, free_port_pair, main, only_file, read_recording  # noqa


def send_run(sock, port, session, seqs, serial, pause_every=50):
    for i, q in enumerate(seqs):
        sock.sendto(datagram(session, q, encode_frame(serial, usec=q & 0xFFFFFFFF), 1_700_000_000_000_000 + q),
                    ("127.0.0.1", port))
        if i % pause_every == pause_every - 1:
            time.sleep(0.005)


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


def case_capture(rig):
    """GIVEN a client recording a server's session, WHEN one datagram from the
    server's address carries the live session and a sequence 1 000 000 ahead,
    THEN the recording goes on (every real frame recorded, the forged one
    not, counted as suspect) and exit is 0; a real restart (new session) and a
    real outage of 5000 frames resync with no frame of the new run lost."""
    port = free_port_pair()
    client = rig.client("client", "--server", "127.0.0.1", str(port), "--output", rig.path("rec"),
                        "--no-command-channel", stdin=subprocess.PIPE)
    rig.wait_for_text("client", "receiving from 1 server(s)")
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    session, real, forged = 0x1234ABCD, 0x0A0A0A, 0x0F0F0F
    send_run(s, port, session, range(0, 200), real)
    send_run(s, port, session, [1_000_199], forged)
    send_run(s, port, session, range(200, 400), real)
    send_run(s, port, 0x77777777, range(0, 100), real)          # the server restarted
    send_run(s, port, 0x77777777, range(5100, 5200), real)      # an outage of 5000 frames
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


CASES = {
    "capture": case_capture,
    "client_write_error": case_client_write_error,
}

if __name__ == "__main__":
    sys.exit(main(CASES))
