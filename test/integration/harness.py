"""Process-level test harness: real boomsense-replay-bytes (ptys),
boomsense-server and boomsense-client processes on loopback. Standard
library only."""

import os
import random
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time

FRAME_SIZE = 24


# Sanitizer builds run several times slower: ctest passes the factor
# (cmake/TestTools.cmake) and every "wait until" deadline below scales by it.
# Deadlines that are the behaviour under test (exit within 1 s) do not.
TIME_SCALE = float(os.environ.get("BOOMSENSE_TIME_SCALE", "1") or 1)


def scaled(seconds):
    """A deadline for something that must happen eventually, in this build's time."""
    return seconds * TIME_SCALE


class Failure(Exception):
    pass


class Skip(Exception):
    """The case cannot run on this machine for want of what no package gives
    (no CAN in the kernel): exit 77. A missing tool is a failure (tool())."""


# Names whose program is spelt otherwise (cmake/TestTools.cmake's table).
_TOOL_PROGRAMS = {"systemd_analyze": "systemd-analyze", "qemu_system_arm": "qemu-system-arm",
                  "arm_none_eabi_gxx": "arm-none-eabi-g++", "arm_none_eabi_size": "arm-none-eabi-size",
                  "libfaketime": "/usr/lib/x86_64-linux-gnu/faketime/libfaketime.so.1"}


def tool(name):
    """The path of a tool the tests need, as configure found it
    (cmake/TestTools.cmake passes BOOMSENSE_TOOL_<NAME>); a failure naming
    the tool when it was not found, never a skip."""
    var = "BOOMSENSE_TOOL_" + name.upper().replace("-", "_").replace("+", "X")
    path = os.environ.get(var, "")
    if not path and "BOOMSENSE_TIME_SCALE" not in os.environ:
        # Run by hand, not by ctest: Debian's folders only.
        program = _TOOL_PROGRAMS.get(name, name)
        path = program if os.path.isabs(program) else shutil.which(program, path="/usr/sbin:/usr/bin:/sbin:/bin") or ""
    if not path or not os.path.exists(path):
        raise Failure(f"{name} was not found at configure time ({var} unset): run scripts/install-deps.sh "
                      "and configure again")
    return path


def check(cond, what):
    if not cond:
        raise Failure(what)


def wait_until(pred, timeout_s, what, poll_s=0.1, scale=True):
    """pred()'s first true value, polled every poll_s; a Failure(what) after
    timeout_s (scaled() unless scale is False)."""
    end = time.monotonic() + (scaled(timeout_s) if scale else timeout_s)
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(poll_s)
    raise Failure(what)


def take_flag(args, flag):
    """Whether flag is among args (a list), removed from it."""
    if flag not in args:
        return False
    args.remove(flag)
    return True


def take_option(args, option, default=None, convert=str):
    """The value after option in args (a list), both removed; default without it."""
    if option not in args:
        return default
    i = args.index(option)
    value = convert(args[i + 1])
    del args[i:i + 2]
    return value


def recv_all(sock, size=65536):
    """Everything sock receives until the peer closes."""
    data = b""
    while True:
        chunk = sock.recv(size)
        if not chunk:
            return data
        data += chunk


def receive(sock, stop, size=65536, timeout_s=0.2, stream=True):
    """The chunks sock receives until the event stop is set, polling every
    timeout_s; a stream also ends when the peer closes (a datagram may be empty)."""
    sock.settimeout(timeout_s)
    while not stop.is_set():
        try:
            data = sock.recv(size)
        except socket.timeout:
            continue
        if stream and not data:
            return
        yield data


def free_port_pair(rng=random.Random()):
    """An even UDP port P with TCP P+1 free too (ctest may run tests in parallel).
    Below Linux's ephemeral range (32768 up): a socket that sends without
    binding, such as a test's own sender, takes its port from there, and so
    could take one of a block that was free a moment before."""
    for _ in range(200):
        port = rng.randrange(20000, 32000, 2)
        if _pair_free(port):
            return port
    raise Failure("no free port pair")


def free_port_block(count):
    """count servers with ports base, base+2, ... all free (for --count)."""
    for _ in range(100):
        base = free_port_pair()
        if all(_pair_free(base + 2 * i) for i in range(count)):
            return base
    raise Failure("no free port block")


def _pair_free(port):
    try:
        u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        u.bind(("0.0.0.0", port))
        t = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        t.bind(("0.0.0.0", port + 1))
        u.close()
        t.close()
        return True
    except OSError:
        return False


class Rig:
    """Owns the processes of one test and a scratch directory."""

    def __init__(self, bindir, name):
        self.bindir = bindir
        self.dir = tempfile.mkdtemp(prefix=f"bs_{name}_")
        self.procs = []

    def path(self, name):
        return os.path.join(self.dir, name)

    def write(self, name, text):
        """Writes text to the scratch file name: its path."""
        path = self.path(name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def spawn(self, tag, args, stdin=subprocess.DEVNULL, stdout=None, env=None, preexec_fn=None):
        err = open(self.path(tag + ".err"), "wb")
        out = stdout if stdout is not None else open(self.path(tag + ".out"), "wb")
        p = subprocess.Popen(args, stdin=stdin, stdout=out, stderr=err, env=env, preexec_fn=preexec_fn)
        p.tag = tag
        self.procs.append(p)
        return p

    def replayer(self, tag, link, *extra):
        return self.spawn(tag, [os.path.join(self.bindir, "boomsense-replay-bytes"), "--link", link, *extra])

    def server(self, tag, port, device, *extra, env=None):
        return self.spawn(tag, [os.path.join(self.bindir, "boomsense-server"), "127.0.0.1", str(port), device,
                                "115200", *extra], env=env)

    def client(self, tag, *args, stdin=subprocess.DEVNULL, preexec_fn=None):
        return self.spawn(tag, [os.path.join(self.bindir, "boomsense-client"), *args], stdin=stdin,
                          preexec_fn=preexec_fn)

    def stderr_of(self, tag):
        with open(self.path(tag + ".err"), "rb") as f:
            return f.read().decode(errors="replace")

    def wait_for_path(self, path, timeout_s=5.0):
        timeout_s = scaled(timeout_s)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if os.path.lexists(path):
                return
            time.sleep(0.02)
        raise Failure(f"{path} did not appear within {timeout_s} s")

    def wait_for_text(self, tag, text, timeout_s=5.0):
        timeout_s = scaled(timeout_s)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if text in self.stderr_of(tag):
                return
            time.sleep(0.02)
        raise Failure(f"{tag}: '{text}' not logged within {timeout_s} s:\n{self.stderr_of(tag)}")

    def stop(self, proc, sig=signal.SIGINT, within_s=1.0):
        """Signals a process and returns (exit code, seconds it took)."""
        t0 = time.monotonic()
        proc.send_signal(sig)
        try:
            rc = proc.wait(timeout=within_s + scaled(4.0))
        except subprocess.TimeoutExpired:
            proc.kill()
            raise Failure(f"{proc.tag} did not exit after {sig!s}")
        return rc, time.monotonic() - t0

    def cleanup(self):
        for p in self.procs:
            if p.poll() is None:
                p.kill()
                p.wait()


class Procs(list):
    """The processes a script starts itself, for stop_processes()."""

    def start(self, cmd, **kw):
        p = subprocess.Popen(cmd, **kw)
        self.append(p)
        return p


def start_live_chain(procs, sim, tmp, sim_toml, can_log, *sim_args, bindir=None, scale=True):
    """Started into procs (a Procs): `SIM sim --live` (six ptys in tmp/pty, the
    ECU's CAN on the open file can_log, stderr in tmp/sim.log) -> six
    boomsense-server of bindir (default SIM's directory; stderr in
    tmp/serverN.log) on a free port block. Returns (first port, the servers)."""
    pty = os.path.join(tmp, "pty")
    procs.start([sim, "sim", "--live", *sim_args, "--seed", "1", "--pty-dir", pty, "--duration", "0",
                 "--config", sim_toml], stdout=can_log, stderr=open(os.path.join(tmp, "sim.log"), "wb"))
    for i in range(1, 7):
        link = os.path.join(pty, f"unit{i}")
        # The simulator builds its scene before it opens the ptys: up to a
        # minute under the sanitizers on a loaded machine.
        wait_until(lambda: os.path.exists(link), 60, f"simulator made no {link}", 0.02, scale)
    base = free_port_block(6)
    servers = [procs.start([os.path.join(bindir or os.path.dirname(sim), "boomsense-server"), "127.0.0.1",
                            str(base + 2 * (i - 1)), os.path.join(pty, f"unit{i}"), "115200"],
                           stderr=open(os.path.join(tmp, f"server{i}.log"), "wb")) for i in range(1, 7)]
    return base, servers


def calib_with_impacts(tmp, pose_calib, impacts_json):
    """tmp/calib holding POSE_CALIB's pose.json and IMPACTS_JSON as impacts.json."""
    calib = os.path.join(tmp, "calib")
    os.makedirs(calib)
    shutil.copy(os.path.join(pose_calib, "pose.json"), calib)
    shutil.copy(impacts_json, os.path.join(calib, "impacts.json"))
    return calib


def stop_processes(procs, within_s=5.0):
    """SIGTERM to every process still running, then wait for each (SIGKILL
    after within_s): the cleanup of the scripts that start their own chain."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        try:
            p.wait(within_s)
        except subprocess.TimeoutExpired:
            p.kill()


def read_log(path):
    """Frames the replayer wrote: list of (index, frame bytes, write_time_us)."""
    frames, corrupt = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("# corrupt"):
                corrupt.append(bytes.fromhex(line.split("\t")[1].strip()))
                continue
            if line.startswith("#"):
                continue
            idx, _serial, _usec, t_us, hexframe = line.rstrip("\n").split("\t")
            frames.append((int(idx), bytes.fromhex(hexframe), int(t_us)))
    return frames, corrupt


def frame_fields(frame):
    """The 13-column row's frame part, in recording column order:
    ax ay az gx gy gz temp serial usec (INTERFACES 1 and 2)."""
    check(len(frame) == FRAME_SIZE and frame[0] == 0x0D, "not a frame")
    ax, ay, az, gx, gy, gz, temp = struct.unpack(">7h", frame[4:18])
    serial = int.from_bytes(frame[1:4], "big")
    (usec,) = struct.unpack(">I", frame[18:22])
    return (ax, ay, az, gx, gy, gz, temp, serial, usec)


def read_recording(path):
    """Rows of a recording as tuples: (frame fields..., send_us, recv_us)."""
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            check(line.endswith("\n"), f"{path}:{n}: no LF")
            check(line.rstrip("\n") == line.rstrip("\n").rstrip(" \t"), f"{path}:{n}: trailing blanks")
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            c = [int(x) for x in line.split("\t")]
            check(len(c) == 13, f"{path}:{n}: {len(c)} columns")
            fields = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[12])
            rows.append((fields, c[8] * 1_000_000 + c[9], c[10] * 1_000_000 + c[11]))
    return rows


def only_file(directory, prefix):
    names = sorted(n for n in os.listdir(directory) if n.startswith(prefix) and n.endswith(".tsv"))
    check(len(names) == 1, f"expected one {prefix}*.tsv in {directory}, found {names}")
    return os.path.join(directory, names[0])


def command(port, line, timeout_s=2.0):
    """Sends one line to a server's command channel, returns the reply line."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as s:
        s.sendall(line.encode() + b"\n")
        data = b""
        while not data.endswith(b"\n"):
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
        return data.decode(errors="replace").strip()


def datagram(session, seq, frame, send_us):
    """A version-1 datagram with one record (docs/protocol.md)."""
    return b"BS" + bytes([1, 1]) + struct.pack(">II", session, seq) + struct.pack(">q", send_us) + frame


def encode_frame(serial, ax=0, ay=0, az=4096, gx=0, gy=0, gz=0, temp=-3920, usec=0):
    body = bytes([0x0D]) + serial.to_bytes(3, "big") + struct.pack(">7hI", ax, ay, az, gx, gy, gz, temp, usec)
    return body + struct.pack(">H", sum(body) & 0xFFFF)


def cases_in(namespace):
    """The case_NAME functions of a test module's globals() as {NAME: function}, in order."""
    return {k[len("case_"):]: v for k, v in namespace.items() if k.startswith("case_") and callable(v)}


def run_case(rig, name, case, *args, errors=(Failure,), tail=3000):
    """Runs case(rig, *args) and prints PASS/SKIP/FAIL: the exit status. On a
    failure, the scratch directory is kept and each process's stderr shown."""
    t0 = time.monotonic()
    try:
        case(rig, *args)
    except Skip as e:
        print(f"SKIP {name}: {e}")
        return 77
    except errors as e:
        print(f"FAIL {name}: {e}\n(scratch directory kept: {rig.dir})", file=sys.stderr)
        for p in rig.procs:
            print(f"--- {p.tag} stderr:\n{rig.stderr_of(p.tag)[-tail:]}", file=sys.stderr)
        return 1
    finally:
        rig.cleanup()
    shutil.rmtree(rig.dir, ignore_errors=True)
    print(f"PASS {name} ({time.monotonic() - t0:.1f} s)")
    return 0


def main(cases):
    """Runs the case named on the command line: harness.py BINDIR CASE."""
    if len(sys.argv) != 3 or sys.argv[2] not in cases:
        print(f"usage: {sys.argv[0]} BINDIR ({'|'.join(cases)})", file=sys.stderr)
        return 2
    bindir, name = sys.argv[1], sys.argv[2]
    return run_case(Rig(bindir, name), name, cases[name])
