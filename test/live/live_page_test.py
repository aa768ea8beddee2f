"""Process-level test of the live page (issue 9): `boomsense sim --live`
(six ptys + candump stream) -> six boomsense-server -> boomsense-client with
the online estimator, --http and the --live terminal view (to /dev/null: its
thread runs beside the page server's, which the tsan preset checks) on
loopback; headless Chromium loads the page
and the test checks what the page shows. Also: a browser that never reads and
one that disconnects mid-stream, and a unit that drops out, leave the
estimator and the recording undisturbed.

    live_page_test.py BINDIR CALIB_DIR CRANE_TOML [--screenshot PNG] [--keep DIR] [--sanitized] [--sim EXE]

--sim EXE: the `boomsense` that runs `sim --live` (default BINDIR's): the
simulator is test equipment, so the tsan preset runs an optimised one.

--sanitized (ASan/UBSan or TSan build): the rates (updates per second, rows per
second) are only required to be non-zero; the sanitized estimator cannot
keep 6 kHz on a loaded 2-core machine, and speed is the release build's test.

Exit 0: pass; 1: failure (one line why; a missing chromium is one).
Standard library only."""

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "integration"))
from harness import Failure, Procs, check, start_live_chain, stop_processes, take_flag, take_option, tool  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
import cdp  # noqa: E402


def get_state(port):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/state", timeout=2) as r:
        return json.loads(r.read().decode())


def main():
    args = sys.argv[1:]
    screenshot = take_option(args, "--screenshot", convert=os.path.abspath)
    keep = take_option(args, "--keep", convert=os.path.abspath)
    sanitized = take_flag(args, "--sanitized")
    min_rate, min_updates, min_rows_per_s = (0.1, 1, 1) if sanitized else (10, 30, 4000)
    sim = take_option(args, "--sim", convert=os.path.abspath)
    bindir, calib, crane = (os.path.abspath(a) for a in args[:3])
    sim = sim or os.path.join(bindir, "boomsense")
    try:
        chromium = tool("chromium")
    except Failure as e:
        print(f"live_page_test: FAIL: {e}")
        return 1

    tmp = tempfile.mkdtemp(prefix="boomsense-live-")
    procs = Procs()
    start = procs.start

    try:
        base, servers = start_live_chain(procs, sim, tmp, os.path.join(os.path.dirname(crane), "sim.toml"),
                                         open(os.path.join(tmp, "can.log"), "wb"), bindir=bindir, scale=False)
        client_err_path = os.path.join(tmp, "client.log")
        client = start([os.path.join(bindir, "boomsense-client"), "--count", "6", "--base-port", str(base),
                        "--config", crane, "--calib", calib, "--live", "--http", "0", "--can-log",
                        os.path.join(tmp, "can.log"), "--output", os.path.join(tmp, "rec")],
                       stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=open(client_err_path, "wb"))

        port = None
        deadline = time.time() + 15
        while time.time() < deadline and port is None:
            m = re.search(r"live page on http://127\.0\.0\.1:(\d+)/", open(client_err_path).read())
            if m:
                port = int(m.group(1))
            check(client.poll() is None, "client exited: " + open(client_err_path).read().strip()[-300:])
            time.sleep(0.05)
        check(port is not None, "client never printed the page address")

        # The estimator runs: angles and the CAN reference appear.
        deadline = time.time() + 30
        state = {}
        while time.time() < deadline:
            state = get_state(port)
            if state.get("estimate") and state.get("reference") and state.get("angle_outputs", 0) > 50:
                break
            time.sleep(0.2)
        check(state.get("estimate"), f"no joint angles after 30 s: {json.dumps(state)[:300]}")
        check(state.get("reference"), "no CAN reference pose after 30 s")
        est, ref = state["estimate"], state["reference"]
        check(abs(est["q2_deg"] - ref["q2_deg"]) < 5 and abs(est["q3_deg"] - ref["q3_deg"]) < 5,
              f"estimate far from the reference: q2 {est['q2_deg']:.2f} vs {ref['q2_deg']:.2f}, "
              f"q3 {est['q3_deg']:.2f} vs {ref['q3_deg']:.2f}")

        # The event stream itself (socket level): >= 10 updates per second.
        sse = socket.create_connection(("127.0.0.1", port))
        sse.sendall(b"GET /events HTTP/1.1\r\n\r\n")
        sse.settimeout(0.2)
        text, t_end = b"", time.time() + 2.0
        while time.time() < t_end:
            try:
                text += sse.recv(1 << 16)
            except socket.timeout:
                pass
        sse.close()
        sse_rate = text.count(b"\ndata: ") / 2.0
        check(sse_rate >= min_rate, f"event stream carries {sse_rate:.1f} updates per s (>= {min_rate} wanted)")

        # A browser that never reads, and one that goes away mid-stream.
        stuck = socket.create_connection(("127.0.0.1", port))
        stuck.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        stuck.sendall(b"GET /events HTTP/1.1\r\n\r\n")
        for _ in range(5):
            gone = socket.create_connection(("127.0.0.1", port))
            gone.sendall(b"GET /events HTTP/1.1\r\n\r\n")
            gone.recv(100)
            gone.close()
        rows_before = get_state(port)["rows"]
        t_before = time.time()

        # The page in headless Chromium (real time, DevTools protocol): what
        # it shows after 3 s of the event stream.
        browser = cdp.Browser(chromium, os.path.join(tmp, "chromium-profile"), f"http://127.0.0.1:{port}/",
                              1000, 800)
        try:
            # Chromium's start under load is not the page's business: count
            # from the first update on.
            deadline = time.time() + 30
            first = 0
            while time.time() < deadline and first == 0:
                first = int(browser.evaluate("Number(document.getElementById('updates').textContent)") or 0)
                time.sleep(0.1)
            check(first > 0, "the page received no update in 30 s")
            time.sleep(3.0)
            dom = browser.dom()
            if screenshot:
                browser.screenshot(screenshot)
        finally:
            browser.close()
        check('data-drawn="yes"' in dom, "the page drew no crane (no svg with data-drawn=yes)")
        check(dom.count('data-drawn="yes"') >= 2, "the page drew the estimate but not the CAN reference pose")
        for name in ("q2", "q3", "ref-q2", "ref-q3"):
            m = re.search(rf'id="{name}"[^>]*>(-?\d+\.\d\d) deg<', dom)
            check(m, f"the page shows no angle in #{name}")
        for unit in range(1, 7):
            m = re.search(rf'<tr data-unit="{unit}"[^>]*>(.*?)</tr>', dom)
            check(m, f"the page shows no row for unit {unit}")
            check(re.search(r"\d+ Hz", m.group(1)) and " C<" in m.group(1),
                  f"unit {unit} row lacks rate or temperature: {m.group(1)[:200]}")
        m = re.search(r'id="updates">(\d+)<', dom)
        got = int(m.group(1)) - first if m else 0
        check(got >= min_updates, f"page received {got} updates in 3 s (>= {min_updates} wanted)")
        m = re.search(r'id="update-rate">([\d.]+)<', dom)
        check(m and float(m.group(1)) >= min_rate, f"page update rate {m.group(1) if m else '?'} per s is below 10")
        print(f"live_page_test: page shows q2 {re.search(r'id=.q2.[^>]*>([^<]*)<', dom).group(1)}, "
              f"{m.group(1)} updates/s in the page, {sse_rate:.1f} on the stream")

        # A unit drops out (server 6 = the chassis unit, not needed by the
        # angles): its row goes stale, the angles go on.
        servers[5].send_signal(signal.SIGTERM)
        servers[5].wait(5)
        outputs_before = get_state(port)["angle_outputs"]
        # The sanitized client runs slower than real time: give it longer and
        # only require that the angles still advance.
        time.sleep(6.0 if sanitized else 2.0)
        state = get_state(port)
        check(state["units"][5]["stale"], "unit 6 is not shown as silent after its server stopped")
        check(state["angle_outputs"] > outputs_before + (0 if sanitized else 100),
              "joint angles stopped when unit 6 dropped out")

        # The recording went on at full rate throughout (5 units now).
        rows_after = state["rows"]
        rate = (rows_after - rows_before) / (time.time() - t_before)
        check(rate > min_rows_per_s, f"recording rate fell to {rate:.0f} rows/s with a stuck and a vanished browser")
        stuck.close()

        client.send_signal(signal.SIGINT)
        rc = client.wait(10)
        log = open(client_err_path).read()
        check(rc == 0, f"client exited {rc} on SIGINT: {log.strip()[-300:]}")
        m = re.search(r"latency frame->angle p50 ([\d.]+) ms p99 ([\d.]+) ms", log)
        check(m, "client printed no latency summary")
        m2 = re.search(r"stopped: (\d+) frames recorded to (\S+), lost (\d+)", log)
        check(m2, "client printed no summary")
        lines = sum(1 for line in open(m2.group(2)) if not line.startswith("#"))
        check(lines == int(m2.group(1)), f"recording has {lines} rows, client says {m2.group(1)}")
        print(f"live_page_test: ok: {lines} rows recorded, latency p50 {m.group(1)} ms p99 {m.group(2)} ms, "
              f"{rate:.0f} rows/s while browsers misbehaved")
        if keep:
            os.makedirs(keep, exist_ok=True)
            shutil.copy(client_err_path, keep)
        return 0
    except Failure as e:
        print(f"live_page_test: FAIL: {e}")
        for name in ("client.log", "sim.log"):
            path = os.path.join(tmp, name)
            if os.path.exists(path):
                print(f"--- {name} (tail)\n" + open(path, errors="replace").read()[-1500:])
        return 1
    finally:
        stop_processes(procs)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
