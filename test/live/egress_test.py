"""Process-level test of the client's channels beyond the cabin (issue 15):
MQTT telemetry against a real mosquitto broker and the pose on CAN as a
candump stream.

    egress_test.py BINDIR CRANE_TOML POSE_CALIB_DIR IMPACTS_JSON CAN_OUT_CHECK [--sanitized]

The chain: `boomsense sim --live --programme impacts` (six ptys, strikes on
the boom, the ECU's CAN reference on stdout) -> six boomsense-server ->
boomsense-client --calib (pose.json + impacts.json) --mqtt --can-out-log.

Checked, in this order:
  0. bad CAN output settings (an existing file, an interface this kernel
     cannot open, the ECU's source address) fail at start in one line;
  1. the broker is absent at start: the client says so once and records anyway;
  2. the broker starts: the client connects by itself (back-off), `status` is
     retained `online`, pose messages arrive at the configured rate with the
     schema of docs/mqtt.md, `units` once a second for six units;
  3. the broker is killed (SIGKILL) and restarted while strikes go on: every
     impact the client detected, those of the outage included, arrives
     (ids 1..N, QoS 1, a persistent subscriber session), pose resumes;
  4. the client stops: `status` becomes `offline` (retained);
  5. the CAN stream, decoded by the project's own candump reader and the
     [can.output] layout (CAN_OUT_CHECK), holds the address claim, the pose
     at the configured rate, and values that follow the ECU's reference.

Exit 0: pass, 1: failure (one line why; a missing mosquitto is one).
Standard library only."""

import getpass
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "integration"))
from harness import (Failure, Procs, calib_with_impacts, check, free_port_pair, start_live_chain,  # noqa: E402
                     stop_processes, take_flag, tool, wait_until)


def get_state(port):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/state", timeout=2) as r:
        return json.loads(r.read().decode())


def wait_for(pred, timeout_s, what, poll_s=0.1):
    return wait_until(pred, timeout_s, what, poll_s, scale=False)


class Broker:
    """A real mosquitto on a loopback port, persistent (autosave every
    second) so that a subscriber's session survives a SIGKILL."""

    def __init__(self, tmp, port):
        self.dir = os.path.join(tmp, "broker")
        os.makedirs(self.dir, exist_ok=True)
        self.conf = os.path.join(self.dir, "mosquitto.conf")
        with open(self.conf, "w") as f:
            # `user`: run as root, mosquitto would switch to user mosquitto
            # and could not write its database into our temporary directory.
            f.write(f"user {getpass.getuser()}\nlistener {port} 127.0.0.1\nallow_anonymous true\npersistence true\n"
                    f"persistence_location {self.dir}/\nautosave_interval 1\n")
        self.port = port
        self.proc = None
        self.log = os.path.join(self.dir, "mosquitto.log")

    def start(self):
        self.proc = subprocess.Popen([tool("mosquitto"), "-c", self.conf], stdout=subprocess.DEVNULL,
                                     stderr=open(self.log, "ab"))
        wait_for(lambda: self.proc.poll() is None and "Opening ipv4 listen socket" in open(self.log).read(),
                 10, "mosquitto did not start: " + open(self.log).read()[-300:])

    def kill(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()


class Subscriber:
    """mosquitto_sub with a persistent session (-c, QoS 1): lines
    `<unix time> <topic> <payload>`; it reconnects by itself."""

    def __init__(self, tmp, port, crane):
        self.path = os.path.join(tmp, "sub.txt")
        self.proc = subprocess.Popen(
            [tool("mosquitto_sub"), "-h", "127.0.0.1", "-p", str(port), "-c", "-i", "boomsense-egress-test", "-q", "1",
             "-t", f"boomsense/{crane}/#", "-F", "%U %t %p"],
            stdout=open(self.path, "wb"), stderr=subprocess.DEVNULL)

    def messages(self):
        out = []
        with open(self.path, "rb") as f:
            for line in f.read().decode(errors="replace").splitlines():
                parts = line.split(" ", 2)
                if len(parts) == 3:
                    out.append((float(parts[0]), parts[1], parts[2]))
        return out


def retained_status(port, crane):
    r = subprocess.run([tool("mosquitto_sub"), "-h", "127.0.0.1", "-p", str(port), "-t", f"boomsense/{crane}/status",
                        "-C", "1", "-W", "3"], capture_output=True, text=True)
    return r.stdout.strip()


def main():
    args = sys.argv[1:]
    sanitized = take_flag(args, "--sanitized")
    bindir, crane_toml, pose_calib, impacts_json, can_out_check = (os.path.abspath(a) for a in args[:5])
    crane = "test-crane"
    pose_hz, can_hz = 20.0, 100.0
    tmp = tempfile.mkdtemp(prefix="boomsense-egress-")
    procs = Procs()
    start = procs.start

    broker = None
    sub = None
    try:
        calib = calib_with_impacts(tmp, pose_calib, impacts_json)
        # 0. What the CAN output refuses at start: one line, non-zero exit,
        # nothing created. (An existing --can-out-log file is not refused
        # but kept, the next name written: hardening2_restart.)
        existing = os.path.join(tmp, "existing.log")
        with open(existing, "w") as f:
            f.write("kept\n")
        bad_toml = os.path.join(tmp, "bad-output.toml")
        with open(bad_toml, "w") as f:
            f.write(open(crane_toml).read() + "[can.output]\nsource_address = 0x80\n")
        for extra, toml, what in ((["--can-out-interface", "can0"], crane_toml, "socketcan can0"),
                                  (["--can-out-log", os.path.join(tmp, "new.log")], bad_toml, "is the ECU's")):
            r = subprocess.run([os.path.join(bindir, "boomsense-client"), "--count", "6", "--base-port", "41000",
                                "--config", toml, "--calib", pose_calib, "--duration-s", "1", *extra],
                               capture_output=True, text=True, timeout=20)
            lines = [ln for ln in r.stderr.splitlines() if "error" in ln]
            check(r.returncode != 0 and len(lines) == 1 and what in lines[0],
                  f"{extra}: exit {r.returncode}, stderr {r.stderr.strip()[-200:]!r}")
        check(open(existing).read() == "kept\n", "an existing file was written over")
        check(not os.path.exists(os.path.join(tmp, "new.log")), "a refused output was created anyway")

        ecu_log = os.path.join(tmp, "ecu.log")
        base, _servers = start_live_chain(procs, os.path.join(bindir, "boomsense"), tmp,
                                          os.path.join(os.path.dirname(crane_toml), "sim.toml"), open(ecu_log, "wb"),
                                          "--programme", "impacts", scale=False)

        # 1. No broker at start.
        mqtt_port = free_port_pair() + 1
        can_out = os.path.join(tmp, "pose-can.log")
        client_log = os.path.join(tmp, "client.log")
        client = start([os.path.join(bindir, "boomsense-client"), "--count", "6", "--base-port", str(base),
                        "--config", crane_toml, "--calib", calib, "--http", "0", "--can-log", ecu_log,
                        "--mqtt", f"mqtt://127.0.0.1:{mqtt_port}", "--crane-id", crane, "--mqtt-hz", str(pose_hz),
                        "--can-out-log", can_out, "--can-out-hz", str(can_hz), "--output", os.path.join(tmp, "rec")],
                       stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=open(client_log, "wb"))

        def client_text():
            check(client.poll() is None, "client exited: " + open(client_log).read().strip()[-400:])
            return open(client_log).read()

        page = int(wait_for(lambda: re.search(r"live page on http://127\.0\.0\.1:(\d+)/", client_text()), 60,
                            "client never printed the page address").group(1))
        wait_for(lambda: "MQTT broker" in client_text(), 20, "client did not say the broker is absent")
        wait_for(lambda: (get_state(page).get("angle_outputs") or 0) > 50, 60, "no joint angles within 60 s")
        rec = [os.path.join(tmp, f) for f in os.listdir(tmp) if f.startswith("rec")]
        check(len(rec) == 1 and os.path.getsize(rec[0]) > 100_000, "the client does not record without a broker")
        check(client_text().count("MQTT broker") == 1, "the absent broker was said more than once")

        # 2. The broker comes up; the client connects on its own.
        broker = Broker(tmp, mqtt_port)
        broker.start()
        sub = Subscriber(tmp, mqtt_port, crane)
        wait_for(lambda: "MQTT: publishing to" in client_text(), 40, "client did not connect to the broker")
        check(retained_status(mqtt_port, crane) == "online", "status is not retained 'online'")
        time.sleep(4.0)
        msgs = sub.messages()
        poses = [(t, json.loads(p)) for t, topic, p in msgs if topic.endswith("/pose")]
        units = [json.loads(p) for _, topic, p in msgs if topic.endswith("/units")]
        check(len(poses) > 20, f"only {len(poses)} pose messages in 4 s")
        # The rate on the client's timeline (the estimates' times), not on
        # the subscriber's receive times, which bunch up when a loaded
        # machine delays the broker: the median interval is the period, and
        # the mean rate is not far below it.
        ts = [pp["t_s"] for _, pp in poses]
        gaps = sorted(b - a for a, b in zip(ts, ts[1:]))
        median_ms = 1e3 * gaps[len(gaps) // 2]
        # (Under the sanitizers the estimator itself is too slow for a
        # steady grid: there only a rate that is not absurd is required.)
        tol = 1.0 if sanitized else 0.1
        check(abs(median_ms - 1e3 / pose_hz) <= tol * 1e3 / pose_hz,
              f"pose every {median_ms:.1f} ms (median; {1e3 / pose_hz:.0f} configured)")
        rate = (len(ts) - 1) / (ts[-1] - ts[0])
        check((0.2 if sanitized else 0.5) * pose_hz <= rate <= 1.1 * pose_hz,
              f"pose at {rate:.1f} Hz ({pose_hz} configured)")
        p = poses[-1][1]
        for key in ("t_s", "q1_deg", "q2_deg", "q3_deg", "q4_m", "tool_m", "quality", "still"):
            check(key in p, f"pose message lacks '{key}': {json.dumps(p)[:200]}")
        check(len(p["tool_m"]) == 3 and all(isinstance(v, (int, float)) for v in p["tool_m"]),
              "tool_m is not x, y, z")
        reach = (p["tool_m"][0] ** 2 + p["tool_m"][1] ** 2) ** 0.5
        check(1.0 < reach < 12.0, f"tool {reach:.2f} m from the slew axis: not on a crane of this size")
        check(set(p["quality"]) == {"q1", "q2", "q3", "q4"} and p["quality"]["q2"] == "ok"
              and p["quality"]["q4"] == "reference", f"quality flags {p['quality']}")
        check(2 <= len(units) <= 6, f"{len(units)} units messages in 4 s (one a second wanted)")
        check(len(units[-1]["units"]) == 6 and all(u["rate_hz"] > 100 for u in units[-1]["units"]),
              f"units message: {json.dumps(units[-1])[:300]}")

        # 3. The broker dies and comes back while strikes go on.
        def impacts_total():
            return get_state(page).get("impacts_total", 0)

        wait_for(lambda: impacts_total() >= 1, 60, "no impact detected within 60 s of strikes")
        before = impacts_total()
        broker.kill()
        outage_start = time.time()
        wait_for(lambda: impacts_total() > before, 40, "no impact detected during the broker's outage")
        during = impacts_total()
        time.sleep(max(0.0, 3.0 - (time.time() - outage_start)))
        broker.start()
        restart = time.time()
        wait_for(lambda: client_text().count("connected again") >= 1, 40, "client did not reconnect")
        wait_for(lambda: any(t > restart and topic.endswith("/pose") for t, topic, _ in sub.messages()), 20,
                 "no pose messages after the broker came back")
        time.sleep(2.0)
        total = impacts_total()
        # The publisher's figures on the page's /metrics (docs/metrics.md).
        with urllib.request.urlopen(f"http://127.0.0.1:{page}/metrics", timeout=2) as r:
            metrics = r.read().decode()
        def metric(name):
            m = re.search(rf"^{re.escape(name)} (\S+)$", metrics, re.M)
            check(m, f"/metrics has no {name}")
            return float(m.group(1))
        check(metric("boomsense_client_mqtt_connected") == 1 and metric("boomsense_client_mqtt_connects_total") == 2,
              "/metrics: MQTT not connected twice (start, after the outage)")
        check(metric(f'boomsense_client_mqtt_messages_published_total{{topic="boomsense/{crane}/pose"}}') > 20,
              "/metrics: no pose messages counted")
        check(metric("boomsense_client_mqtt_messages_dropped_total") > 0, "/metrics: the outage dropped no pose")

        # 4. Clean stop.
        client.stdin.write(b"quit\n")
        client.stdin.flush()
        client.wait(timeout=10)
        check(client.returncode == 0, f"client exit {client.returncode}: {open(client_log).read()[-300:]}")
        check(retained_status(mqtt_port, crane) == "offline", "status is not retained 'offline' after the stop")
        time.sleep(0.5)
        msgs = sub.messages()
        ids = sorted({json.loads(p)["id"] for _, topic, p in msgs if topic.endswith("/impact")})
        missing = sorted(set(range(1, total + 1)) - set(ids))
        check(not missing, f"impacts {missing[:10]} of 1..{total} never arrived ({during - before} during the outage)")
        imp = [json.loads(p) for _, topic, p in msgs if topic.endswith("/impact")][-1]
        for key in ("id", "t_s", "span", "position", "at_m", "magnitude_mps2", "primary_unit", "units_detected",
                    "fit_cost"):
            check(key in imp, f"impact message lacks '{key}'")
        check(1 <= imp["span"] <= 5 and 0 <= imp["position"] <= 1, f"impact outside the boom: {imp}")
        print(f"egress_test: pose {rate:.1f} Hz, {len(units)} units messages in 4 s; impacts 1..{total} all "
              f"delivered ({during - before} detected while the broker was down)")

        # 5. The CAN stream, decoded by the project's own reader.
        r = subprocess.run([can_out_check, crane_toml, can_out, ecu_log], capture_output=True, text=True)
        check(r.returncode == 0, "can_out_check: " + (r.stdout + r.stderr).strip()[-300:])
        fields = dict(kv.split("=") for kv in r.stdout.split()[1:])
        # The schedule: the median interval is the period; the mean rate is
        # lower only by periods without a fresh estimate (the client counts
        # them), e.g. when a loaded machine starves the simulator.
        median_ms = float(fields["median_interval_ms"])
        check(abs(median_ms - 1e3 / can_hz) <= tol * 1e3 / can_hz,
              f"CAN pose every {median_ms:.2f} ms (median; {1e3 / can_hz:.1f} configured)")
        got_hz = float(fields["rate_hz"])
        check((0.2 if sanitized else 0.5) * can_hz <= got_hz <= 1.02 * can_hz,
              f"CAN pose at {got_hz:.1f} Hz ({can_hz} configured)")
        check(fields["claims"] == "1", f"{fields['claims']} address claims (1 wanted)")
        # Values (scale, byte order, sign, which joint where): the typical
        # error against the ECU. Not the RMS: that is the estimator's
        # business (a starved simulator's bursts can upset it for a moment).
        check(float(fields["q2_median_abs_deg"]) < 3.0 and float(fields["q3_median_abs_deg"]) < 3.0,
              f"CAN pose far from the ECU's reference: {r.stdout.strip()}")
        print("egress_test: " + r.stdout.strip())
        return 0
    except Failure as e:
        print(f"egress_test: FAIL: {e} (files in {tmp})")
        tmp = None
        return 1
    finally:
        stop_processes(procs)
        for p in (sub.proc if sub else None, broker.proc if broker else None):
            if p and p.poll() is None:
                p.kill()
                p.wait()
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
