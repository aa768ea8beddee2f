#!/usr/bin/env python3
"""systemd supervision (issue 15, item 4), with the real systemd tools and
real daemons:

  units          `systemd-analyze verify` accepts deploy/*.service with no
                 warning (ExecStart pointed at this build's binaries) and
                 refuses broken copies of them; the units carry Type=notify,
                 WatchdogSec and the hardening; `systemd-analyze security
                 --offline` scores them (printed; at most 2.0 asserted).
  notify_server  boomsense-server with NOTIFY_SOCKET on this test's own
  notify_client  AF_UNIX datagram socket and WATCHDOG_USEC: READY=1 (only
                 once the device/sockets are open: a daemon that cannot open
                 them never says it), STATUS= lines, WATCHDOG=1 pings more
                 often than the timeout, STOPPING=1 on SIGTERM.

    systemd_test.py BINDIR DEPLOY_DIR CASE
A missing systemd-analyze is a failure that names it."""

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "integration"))
from harness import Failure, Rig, check, free_port_pair, tool  # noqa: E402

WATCHDOG_USEC = 1_000_000


# ---------------------------------------------------------------- units

def installed_copy(unit_path, bindir, directory, edit=None):
    """The unit as `install` would put it, ExecStart pointing at this build."""
    text = open(unit_path).read().replace("/usr/local/bin/", bindir.rstrip("/") + "/")
    if edit:
        text = edit(text)
    out = os.path.join(directory, os.path.basename(unit_path))
    with open(out, "w") as f:
        f.write(text)
    return out


def verify(path):
    """(ok, output): systemd-analyze verify with every warning an error
    (it exits 0 on an unknown key or a value it cannot parse)."""
    name = os.path.basename(path)
    target = os.path.join(os.path.dirname(path), name.replace("@.service", "@test.service"))
    r = subprocess.run([tool("systemd_analyze"), "verify", "--man=no", target], capture_output=True, text=True,
                       cwd=os.path.dirname(path))
    out = (r.stdout + r.stderr).strip()
    return r.returncode == 0 and out == "", out


def directives(path):
    d = {}
    for line in open(path):
        line = line.strip()
        if line and not line.startswith(("#", "[")) and "=" in line:
            k, v = line.split("=", 1)
            d.setdefault(k, []).append(v)
    return d


def case_units(bindir, deploy):
    units = sorted(os.path.join(deploy, n) for n in os.listdir(deploy) if n.endswith(".service"))
    check(len(units) == 2, f"expected the server and client units in {deploy}: {units}")
    tmp = tempfile.mkdtemp(prefix="bs_units_")
    try:
        for unit in units:
            name = os.path.basename(unit)
            d = directives(unit)
            want = {"Type": "notify", "Restart": "on-failure", "NoNewPrivileges": "yes", "ProtectSystem": "strict",
                    "ProtectHome": "yes", "PrivateTmp": "yes", "DevicePolicy": "closed"}
            for k, v in want.items():
                check(d.get(k) == [v], f"{name}: {k}={d.get(k)}, want {v}")
            check(int(d["WatchdogSec"][0]) > 0, f"{name}: WatchdogSec")
            families = d["RestrictAddressFamilies"][0].split()
            check("AF_UNIX" in families and "AF_INET" in families, f"{name}: address families {families}")
            if name.startswith("boomsense-server"):
                check(d.get("SupplementaryGroups") == ["dialout"], f"{name}: SupplementaryGroups")
                check(all(a.startswith("char-tty") for a in d["DeviceAllow"]), f"{name}: DeviceAllow {d['DeviceAllow']}")
            else:
                check(d.get("ReadWritePaths") == ["/var/lib/boomsense/recordings"], f"{name}: ReadWritePaths")
                check("DeviceAllow" not in d, f"{name}: the client needs no device")
            ok, out = verify(installed_copy(unit, bindir, tmp))
            check(ok, f"{name}: systemd-analyze verify:\n{out}")
            # The checker can fail: broken copies are refused.
            broken = {
                "misspelled key": lambda t: t.replace("NoNewPrivileges=", "NoNewPrivilege=", 1),
                "bad Type": lambda t: t.replace("Type=notify", "Type=notifyy", 1),
                "bad WatchdogSec": lambda t: re.sub(r"WatchdogSec=\S+", "WatchdogSec=soon", t, count=1),
                "missing binary": lambda t: t.replace(bindir.rstrip("/") + "/boomsense-", "/nonexistent/boomsense-", 1),
            }
            for what, edit in broken.items():
                bad_dir = tempfile.mkdtemp(dir=tmp)
                ok, out = verify(installed_copy(unit, bindir, bad_dir, edit))
                check(not ok, f"{name} with a {what}: systemd-analyze verify did not object")
            r = subprocess.run([tool("systemd_analyze"), "security", "--offline=true", installed_copy(unit, bindir, tmp)],
                               capture_output=True, text=True, cwd=tmp)
            m = re.search(r"Overall exposure level for \S+: ([\d.]+)", r.stdout + r.stderr)
            check(m is not None, f"{name}: no exposure level from systemd-analyze security:\n{r.stdout}{r.stderr}")
            score = float(m.group(1))
            print(f"{name}: systemd-analyze security --offline exposure {score}")
            check(score <= 2.0, f"{name}: exposure {score} > 2.0")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# ---------------------------------------------------------------- notify

class NotifySocket:
    def __init__(self, directory):
        self.path = os.path.join(directory, "notify.sock")
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(self.path)
        self.messages = []  # (monotonic time, {key: value})

    def env(self, **extra):
        e = dict(os.environ)
        e.pop("WATCHDOG_PID", None)
        e.update(NOTIFY_SOCKET=self.path, WATCHDOG_USEC=str(WATCHDOG_USEC), **extra)
        return e

    def collect(self, seconds, until=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.sock.settimeout(max(0.01, end - time.monotonic()))
            try:
                data = self.sock.recv(4096)
            except socket.timeout:
                break
            fields = dict(line.split("=", 1) for line in data.decode().split("\n") if "=" in line)
            self.messages.append((time.monotonic(), fields))
            if until and until(fields):
                break

    def with_key(self, key):
        return [(t, f) for t, f in self.messages if key in f]


def spawn_with(rig, sock, tag, args, **kw):
    err = open(rig.path(tag + ".err"), "wb")
    p = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=open(rig.path(tag + ".out"), "wb"), stderr=err,
                         env=sock.env(), **kw)
    p.tag = tag
    rig.procs.append(p)
    return p


def check_supervised(sock, proc, rig, status_pattern):
    """READY first, STATUS lines, pings faster than the timeout, STOPPING at SIGTERM."""
    sock.collect(10, until=lambda f: "READY" in f)
    ready = sock.with_key("READY")
    check(ready and ready[0][1]["READY"] == "1", f"no READY=1 within 10 s: {sock.messages}")
    check(sock.messages[0][1].get("READY") == "1", f"a message before READY=1: {sock.messages[0]}")
    t_ready = ready[0][0]
    sock.collect(2.6)
    pings = [t for t, f in sock.with_key("WATCHDOG") if f["WATCHDOG"] == "1"]
    check(len(pings) >= 3, f"{len(pings)} WATCHDOG=1 in 2.6 s with WATCHDOG_USEC={WATCHDOG_USEC}")
    gaps = [b - a for a, b in zip([t_ready] + pings, pings)]
    check(max(gaps) < WATCHDOG_USEC * 1e-6, f"a gap of {max(gaps):.3f} s between pings (timeout 1 s)")
    statuses = [f["STATUS"] for _t, f in sock.with_key("STATUS")]
    moving = [s for s in statuses if re.search(status_pattern, s)]
    check(moving, f"no STATUS= line matching {status_pattern!r}: {statuses}")
    proc.send_signal(signal.SIGTERM)
    check(proc.wait(timeout=5) == 0, f"{proc.tag}: exit after SIGTERM")
    sock.collect(0.5, until=lambda f: "STOPPING" in f)
    check(sock.with_key("STOPPING"), "no STOPPING=1 at SIGTERM")
    print(f"{proc.tag}: READY=1, {len(pings)} pings (largest gap {max(gaps):.3f} s), status '{moving[-1]}'")


def check_never_ready(sock, proc, what, who):
    """A daemon that cannot start exits 1 without READY=1; sock forgets what it got."""
    check(proc.wait(timeout=5) == 1, f"{what} did not exit 1")
    sock.collect(0.2)
    check(not sock.with_key("READY"), f"READY=1 from {who}: {sock.messages}")
    sock.messages.clear()


def case_notify_server(bindir, _deploy):
    rig = Rig(bindir, "notify_server")
    try:
        sock = NotifySocket(rig.dir)
        port = free_port_pair()
        # A device that does not exist: an error exit, never READY=1.
        p = spawn_with(rig, sock, "missing", [os.path.join(bindir, "boomsense-server"), "127.0.0.1", str(port),
                                              rig.path("no-such-tty"), "115200"])
        check_never_ready(sock, p, "server without its device", "a server that could not open its device")
        link = rig.path("tty")
        rig.replayer("replay", link, "--forever", "--rate-hz", "500")
        rig.wait_for_path(link)
        p = spawn_with(rig, sock, "server", [os.path.join(bindir, "boomsense-server"), "127.0.0.1", str(port), link,
                                             "115200"])
        check_supervised(sock, p, rig, r"[1-9]\d* frames/s")
    finally:
        rig.cleanup()
        shutil.rmtree(rig.dir, ignore_errors=True)


def case_notify_client(bindir, _deploy):
    rig = Rig(bindir, "notify_client")
    try:
        sock = NotifySocket(rig.dir)
        port = free_port_pair()
        # Its UDP port taken: an error exit, never READY=1.
        blocker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        blocker.bind(("0.0.0.0", port))
        p = spawn_with(rig, sock, "blocked", [os.path.join(bindir, "boomsense-client"), "--server", "127.0.0.1",
                                              str(port), "--output", rig.path("blocked")])
        check_never_ready(sock, p, "client on a taken port", "a client that could not bind")
        blocker.close()
        link = rig.path("tty")
        rig.replayer("replay", link, "--forever", "--rate-hz", "500")
        rig.wait_for_path(link)
        rig.server("server", port, link)
        p = spawn_with(rig, sock, "client", [os.path.join(bindir, "boomsense-client"), "--server", "127.0.0.1",
                                             str(port), "--output", rig.path("rec"), "--no-status"])
        check_supervised(sock, p, rig, r"[1-9]\d* frames/s from 1 of 1 server")
    finally:
        rig.cleanup()
        shutil.rmtree(rig.dir, ignore_errors=True)


CASES = {"units": case_units, "notify_server": case_notify_server, "notify_client": case_notify_client}


def main():
    if len(sys.argv) != 4 or sys.argv[3] not in CASES:
        print(f"usage: {sys.argv[0]} BINDIR DEPLOY_DIR ({'|'.join(CASES)})", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    try:
        CASES[sys.argv[3]](os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]))
    except Failure as e:
        print(f"FAIL {sys.argv[3]}: {e}", file=sys.stderr)
        return 1
    print(f"PASS {sys.argv[3]} ({time.monotonic() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
