#!/usr/bin/env python3
"""Path-delay benchmark: units on different network paths, aligned with the
client's `# path` lines (INTERFACES section 2).

    bench/timing/path_bench.py BINDIR [--units 4] [--slow 2] [--delay-ms 0.4] [--seconds 60]

GIVEN `--units` generated 1 kHz units (boomsense-replay-bytes into ptys, each
write's time logged), each behind its own boomsense-server, the first
`--slow` of them behind a relay that delays every UDP datagram and every byte
of the TCP command channel by `--delay-ms` each way (an Ethernet path with
switches: the simulator's 0.4 ms), WHEN boomsense-client records them and
times `ping` round trips on every command channel, THEN
bench_timing_paths aligns the recording with and without its `# path` lines
and reports each unit's error against the true sample times, and the spread
of the unit means (how far apart units on different paths are).

Not a ctest test: figures go to docs/performance.md (## timing)."""

import argparse
import heapq
import os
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
from harness import free_port_pair, receive, stop_processes  # noqa: E402


class Delay:
    """Delivers (payload, send) items `delay_s` after they were handed in, in order."""

    def __init__(self, delay_s, stop):
        self.delay_s, self.stop = delay_s, stop
        self.heap, self.n, self.cv = [], 0, threading.Condition()
        threading.Thread(target=self.run, daemon=True).start()

    def put(self, payload, send):
        with self.cv:
            heapq.heappush(self.heap, (time.monotonic() + self.delay_s, self.n, payload, send))
            self.n += 1
            self.cv.notify()

    def run(self):
        while not self.stop.is_set():
            with self.cv:
                while not self.heap and not self.stop.is_set():
                    self.cv.wait(0.1)
                if not self.heap:
                    continue
                due, _, payload, send = self.heap[0]
                wait = due - time.monotonic()
                if wait > 0:
                    self.cv.wait(wait)  # a new item cannot be due earlier (same delay)
                    continue
                heapq.heappop(self.heap)
            try:
                send(payload)
            except OSError:
                pass


def relay(server_port, client_port, delay_s, stop):
    """UDP server_port -> client_port and TCP client_port+1 <-> server_port+1, both delayed."""
    u_in = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    u_in.bind(("127.0.0.1", server_port))
    u_out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp = Delay(delay_s, stop)

    def udp_loop():
        for data in receive(u_in, stop, stream=False):
            udp.put(data, lambda d: u_out.sendto(d, ("127.0.0.1", client_port)))

    lst = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    lst.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    lst.bind(("127.0.0.1", client_port + 1))
    lst.listen(4)

    def pump(src, dst, line):
        try:
            for data in receive(src, stop, 4096):
                line.put(data, dst.sendall)
        except OSError:
            pass  # the other side went away: the pump ends

    def tcp_loop():
        lst.settimeout(0.2)
        while not stop.is_set():
            try:
                c, _ = lst.accept()
            except socket.timeout:
                continue
            try:
                s = socket.create_connection(("127.0.0.1", server_port + 1), timeout=2)
            except OSError:
                c.close()
                continue
            for a, b in ((c, s), (s, c)):
                c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                threading.Thread(target=pump, args=(a, b, Delay(delay_s, stop)), daemon=True).start()

    for f in (udp_loop, tcp_loop):
        threading.Thread(target=f, daemon=True).start()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bindir")
    ap.add_argument("--units", type=int, default=4)
    ap.add_argument("--slow", type=int, default=2, help="units behind the delaying relay")
    ap.add_argument("--delay-ms", type=float, default=0.4, help="one-way delay the relay adds")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--ping-interval-s", type=float, default=0.5)
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="boomsense-path-bench-")
    procs, stop = [], threading.Event()
    try:
        servers = []
        for i in range(a.units):
            client_port = free_port_pair()
            server_port = free_port_pair() if i < a.slow else client_port
            while server_port in (client_port, client_port + 1) and i < a.slow:
                server_port = free_port_pair()
            servers.append((client_port, server_port))
            if i < a.slow:
                relay(server_port, client_port, a.delay_ms * 1e-3, stop)
        with open(os.path.join(tmp, "servers.txt"), "w") as f:
            for client_port, _ in servers:
                f.write(f"127.0.0.1 {client_port}\n")
        client = subprocess.Popen([os.path.join(a.bindir, "boomsense-client"), "--servers",
                                   os.path.join(tmp, "servers.txt"), "--output", os.path.join(tmp, "rec"),
                                   "--no-status", "--ping-interval-s", str(a.ping_interval_s)],
                                  stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                  stderr=open(os.path.join(tmp, "client.log"), "wb"))
        procs.append(client)
        n = int(a.seconds * 1000)
        for i, (_, server_port) in enumerate(servers):
            link = os.path.join(tmp, f"imu{i}")
            procs.append(subprocess.Popen([os.path.join(a.bindir, "boomsense-replay-bytes"), "--link", link,
                                           "--generate", str(n), "--rate-hz", "1000", "--serial", str(0x200000 + i),
                                           "--start-delay-s", "1.0", "--log", os.path.join(tmp, f"log{i}.tsv")],
                                          stderr=subprocess.DEVNULL))
            for _ in range(250):
                if os.path.exists(link):
                    break
                time.sleep(0.02)
            procs.append(subprocess.Popen([os.path.join(a.bindir, "boomsense-server"), "127.0.0.1",
                                           str(server_port), link, "115200"], stderr=subprocess.DEVNULL))
        print(f"load average before: {os.getloadavg()[0]:.2f}; {a.units} units, {a.slow} of them "
              f"{a.delay_ms} ms further each way; {a.seconds:.0f} s", flush=True)
        for p in procs[1:1 + 2 * a.units:2]:
            p.wait(timeout=a.seconds + 30)
        time.sleep(1.0)
        client.send_signal(signal.SIGINT)
        client.wait(10)
        rec = [f for f in os.listdir(tmp) if f.startswith("rec_")][0]
        logs = [os.path.join(tmp, f"log{i}.tsv") for i in range(a.units)]
        out = subprocess.run([os.path.join(os.path.dirname(a.bindir), "bench", "timing", "bench_timing_paths"),
                              os.path.join(tmp, rec)] + logs, capture_output=True, text=True)
        print(out.stdout + out.stderr, end="")
        print("slow units (behind the relay):", ", ".join(str(0x200000 + i) for i in range(a.slow)))
        print(f"load average after: {os.getloadavg()[0]:.2f}")
    finally:
        stop.set()
        stop_processes(procs)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
