"""Process-level test of the pose in the messages the crane's neighbours
already read (issue 27): Sparkplug B 3.0 on the MQTT channel against a real
mosquitto, and J1939's standard slope-sensor messages in the CAN output.

    standard_outputs_test.py BINDIR CRANE_TOML POSE_CALIB_DIR IMPACTS_JSON [--sanitized]

The chain: `boomsense sim --live --programme impacts` -> six boomsense-server
-> boomsense-client --calib --mqtt --sparkplug GROUP --sparkplug-host HOST
--can-out-log, with [can.output] messages = ["proprietary", "standard"].

The Sparkplug host here is written from the specification, not from the
client's code: a protobuf wire-format reader (varints, length-delimited and
fixed fields; the field numbers of the specification's Payload, Metric,
PropertySet and PropertyValue) and the session rules it checks:
  1. the primary host's STATE is offline (retained): the edge node connects
     and sends no NBIRTH;
  2. STATE online: NBIRTH (seq 0, bdSeq 0, Node Control/Rebirth false), then
     DBIRTH of "boom" and "unit1".."unit6", each metric with name, datatype
     and (where it has one) its engUnit, before any DDATA; every later message
     takes the next seq (mod 256); the boom's DDATA at the pose rate with
     values near the ECU's reference; impacts as DDATA of Impact/* with ids
     rising from 1;
  3. an NCMD "Node Control/Rebirth" = true: a new NBIRTH (seq 0, the same
     bdSeq) and the DBIRTHs again;
  4. STATE offline again: NDEATH with bdSeq 0, a new connection; STATE
     online: NBIRTH with bdSeq 1 (kept across reconnects);
  5. the client killed (SIGKILL): the broker delivers the will, NDEATH with
     bdSeq 1.
The CAN stream is decoded by a reader written from the SPN definitions
(SSI2 PGN 61481: pitch SPN 4976 and roll SPN 4977, 3 bytes at 1/32768 deg
per bit, offset -250 deg; ARI PGN 61482 and ACCS PGN 61485: 2 bytes per
value, 1/128 deg/s and 0.01 m/s^2 per bit, offsets -250 and -320): four
address claims (0xB0 .. 0xB3, four NAMEs), each sensor's three messages at
the rate, pitch against the ECU's q2 (unit 4) and q2 + q3 + 90 deg (units 3,
2), a roll within 5 deg of zero (the simulated chassis is level; the
clamps are misaligned by up to 4 deg), accelerations of
about g (within 1.2 m/s^2: the test's calibration holds no IMU calibration), figures of merit fully functional.

Exit 0: pass, 1: failure (one line why). Standard library only."""

import getpass
import json
import math
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "integration"))
from harness import (Failure, Procs, calib_with_impacts, check, free_port_pair, scaled, start_live_chain,  # noqa: E402
                     stop_processes, take_flag, tool, wait_until as wait_for)

GROUP, CRANE, HOST = "forestry", "test-crane", "test-host"
DEVICES = ["boom"] + [f"unit{i}" for i in range(1, 7)]


# --- protobuf wire format (the encoding of the Protocol Buffers documentation) ---

def varint(buf, i):
    shift = value = 0
    while True:
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        if b < 0x80:
            return value, i
        shift += 7


def fields(buf):
    """(field number, wire type, value) of a message; bytes for
    length-delimited fields, ints for varints and fixed fields."""
    i, out = 0, []
    while i < len(buf):
        key, i = varint(buf, i)
        num, wt = key >> 3, key & 7
        if wt == 0:
            v, i = varint(buf, i)
        elif wt == 1:
            v = buf[i:i + 8]
            i += 8
        elif wt == 2:
            n, i = varint(buf, i)
            v = buf[i:i + n]
            i += n
        elif wt == 5:
            v = buf[i:i + 4]
            i += 4
        else:
            raise Failure(f"protobuf wire type {wt}")
        out.append((num, wt, v))
    return out


def enc_varint(v):
    out = bytearray()
    while True:
        b = v & 0x7F
        v >>= 7
        if v:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def enc_field(num, wt, payload):
    key = enc_varint((num << 3) | wt)
    if wt == 0:
        return key + enc_varint(payload)
    return key + enc_varint(len(payload)) + payload


# --- Sparkplug B payload (specification 6.4: Payload 1 timestamp, 2 metrics,
# 3 seq; Metric 1 name, 3 timestamp, 4 datatype, 7 is_null, 9 properties,
# 10 int, 11 long, 12 float, 13 double, 14 boolean, 15 string; PropertySet
# 1 keys, 2 values; PropertyValue 1 type, 8 string) ---

DATATYPES = {3: "Int32", 4: "Int64", 7: "UInt32", 8: "UInt64", 9: "Float", 10: "Double", 11: "Boolean",
             12: "String", 13: "DateTime"}


def decode_metric(buf):
    m = {"name": None, "datatype": None, "value": None, "null": False, "props": {}}
    for num, wt, v in fields(buf):
        if num == 1:
            m["name"] = v.decode()
        elif num == 3:
            m["timestamp"] = v
        elif num == 4:
            m["datatype"] = v
        elif num == 7:
            m["null"] = bool(v)
        elif num == 9:
            keys, values = [], []
            for pn, _, pv in fields(v):
                if pn == 1:
                    keys.append(pv.decode())
                elif pn == 2:
                    val = None
                    for qn, _, qv in fields(pv):
                        if qn == 8:
                            val = qv.decode()
                    values.append(val)
            m["props"] = dict(zip(keys, values))
        elif num in (10, 11):
            m["value"] = v
        elif num == 13:
            m["value"] = struct.unpack("<d", v)[0]
        elif num == 12:
            m["value"] = struct.unpack("<f", v)[0]
        elif num == 14:
            m["value"] = bool(v)
        elif num == 15:
            m["value"] = v.decode()
    if m["datatype"] == 3 and isinstance(m["value"], int) and m["value"] >= 2 ** 31:
        m["value"] -= 2 ** 32  # Int32 in int_value: two's complement
    return m


def decode_payload(buf):
    p = {"timestamp": None, "seq": None, "metrics": []}
    for num, wt, v in fields(buf):
        if num == 1:
            p["timestamp"] = v
        elif num == 2:
            p["metrics"].append(decode_metric(v))
        elif num == 3:
            p["seq"] = v
    return p


def rebirth_command():
    metric = (enc_field(1, 2, b"Node Control/Rebirth") + enc_field(3, 0, int(time.time() * 1e3)) +
              enc_field(4, 0, 11) + enc_field(14, 0, 1))
    return enc_field(1, 0, int(time.time() * 1e3)) + enc_field(2, 2, metric)


class Host:
    """The host's subscription to spBv1.0/#: (receive time, topic, payload
    bytes), from mosquitto_sub printing the payload in hex."""

    def __init__(self, port):
        self.port = port
        self.proc = subprocess.Popen(
            [tool("mosquitto_sub"), "-h", "127.0.0.1", "-p", str(port), "-t", "spBv1.0/#", "-q", "1", "-F", "%t %x"],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self.msgs = []
        self.lock = threading.Lock()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            parts = line.decode().strip().split(" ")
            if len(parts) == 2 or (len(parts) == 1 and parts[0]):
                topic, hexpayload = parts[0], parts[1] if len(parts) == 2 else ""
                with self.lock:
                    self.msgs.append((time.time(), topic, bytes.fromhex(hexpayload)))

    def messages(self):
        with self.lock:
            return list(self.msgs)

    def publish(self, topic, payload, retain=False):
        cmd = [tool("mosquitto_pub"), "-h", "127.0.0.1", "-p", str(self.port), "-t", topic, "-q", "1", "-s"]
        if retain:
            cmd.append("-r")
        subprocess.run(cmd, input=payload, check=True, timeout=10)

    def state(self, online):
        self.publish(f"spBv1.0/STATE/{HOST}",
                     json.dumps({"online": online, "timestamp": int(time.time() * 1e3)}).encode(), retain=True)


def kind(topic):
    parts = topic.split("/")
    return parts[2] if len(parts) >= 4 and parts[0] == "spBv1.0" else None


def device(topic):
    parts = topic.split("/")
    return parts[4] if len(parts) == 5 else None


def check_session(msgs, what):
    """The host's rules over a run of messages of our node starting at an
    NBIRTH: seq 0 then +1 mod 256, DBIRTH of a device before its DDATA."""
    ours = [(t, topic, decode_payload(p)) for t, topic, p in msgs if f"/{CRANE}" in topic and kind(topic) != "NCMD"]
    check(ours and kind(ours[0][1]) == "NBIRTH", f"{what}: the first message is {ours[0][1] if ours else 'none'}")
    born = set()
    expect = 0
    for _, topic, p in ours:
        k = kind(topic)
        if k == "NDEATH":
            break
        if k == "NBIRTH" and topic != ours[0][1]:
            raise Failure(f"{what}: NBIRTH on {topic}")
        if k == "NBIRTH":
            expect = 0
            born = set()
        check(p["seq"] == expect, f"{what}: {topic} has seq {p['seq']}, {expect} expected")
        expect = (expect + 1) % 256
        if k == "DBIRTH":
            born.add(device(topic))
        if k == "DDATA":
            check(device(topic) in born, f"{what}: DDATA of {device(topic)} before its DBIRTH")
    return ours


def ecu_reference(path):
    """(t, q2_deg, q3_deg) of the ECU's 0CFF1080 lines (INTERFACES section 3)."""
    out = []
    for line in open(path, errors="replace"):
        m = re.match(r"\((\d+\.\d+)\) \S+ 0CFF1080#([0-9A-Fa-f]{16})", line)
        if m:
            d = bytes.fromhex(m.group(2))
            q2, q3 = struct.unpack("<hh", d[2:6])
            out.append((float(m.group(1)), math.degrees(q2 * 1e-4), math.degrees(q3 * 1e-4)))
    return out


def spn(data, first_byte, nbytes, resolution, offset):
    raw = int.from_bytes(data[first_byte - 1:first_byte - 1 + nbytes], "little")
    if raw > (0xFA << (8 * (nbytes - 1))) | ((1 << (8 * (nbytes - 1))) - 1):
        return None  # an indicator: not available or error
    return raw * resolution + offset


def bits(data, byte, bit, n):
    return (data[byte - 1] >> (bit - 1)) & ((1 << n) - 1)


def main():
    args = sys.argv[1:]
    sanitized = take_flag(args, "--sanitized")
    bindir, crane_toml, pose_calib, impacts_json = (os.path.abspath(a) for a in args[:4])
    pose_hz, can_hz = 20.0, 50.0
    tmp = tempfile.mkdtemp(prefix="boomsense-standard-")
    procs = Procs()
    start = procs.start

    host = None
    try:
        calib = calib_with_impacts(tmp, pose_calib, impacts_json)
        toml = os.path.join(tmp, "crane.toml")
        with open(toml, "w") as f:
            f.write(open(crane_toml).read() + '\n[can.output]\nmessages = ["proprietary", "standard"]\n')

        # A broker, and the host's retained STATE offline before the node comes.
        mqtt_port = free_port_pair() + 1
        conf = os.path.join(tmp, "mosquitto.conf")
        with open(conf, "w") as f:
            f.write(f"user {getpass.getuser()}\nlistener {mqtt_port} 127.0.0.1\nallow_anonymous true\n")
        broker_log = os.path.join(tmp, "mosquitto.log")
        start([tool("mosquitto"), "-c", conf], stdout=subprocess.DEVNULL, stderr=open(broker_log, "wb"))
        wait_for(lambda: "Opening ipv4 listen socket" in open(broker_log).read(), 10, "mosquitto did not start")
        host = Host(mqtt_port)
        host.state(False)

        ecu_log = os.path.join(tmp, "ecu.log")
        base, _servers = start_live_chain(procs, os.path.join(bindir, "boomsense"), tmp,
                                          os.path.join(os.path.dirname(crane_toml), "sim.toml"), open(ecu_log, "wb"),
                                          "--programme", "impacts")
        can_out = os.path.join(tmp, "pose-can.log")
        client_log = os.path.join(tmp, "client.log")
        client = start([os.path.join(bindir, "boomsense-client"), "--count", "6", "--base-port", str(base),
                        "--config", toml, "--calib", calib, "--can-log", ecu_log,
                        "--mqtt", f"mqtt://127.0.0.1:{mqtt_port}", "--crane-id", CRANE, "--mqtt-hz", str(pose_hz),
                        "--sparkplug", GROUP, "--sparkplug-host", HOST,
                        "--can-out-log", can_out, "--can-out-hz", str(can_hz), "--output", os.path.join(tmp, "rec")],
                       stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=open(client_log, "wb"))

        def client_text():
            check(client.poll() is None, "client exited: " + open(client_log).read().strip()[-400:])
            return open(client_log).read()

        # 1. Connected, waiting for the primary host: no birth.
        wait_for(lambda: "waiting for primary host" in client_text(), 60, "client did not wait for the primary host")
        time.sleep(1.0)
        check(not any(kind(t) == "NBIRTH" for _, t, _ in host.messages()), "NBIRTH before the host's STATE online")

        # 2. Online: births, then data.
        host.state(True)
        wait_for(lambda: sum(kind(t) == "DDATA" and device(t) == "boom" for _, t, _ in host.messages()) > 40, 60,
                 "fewer than 40 boom DDATA within 60 s of the host's STATE online")
        wait_for(lambda: sum(kind(t) == "DDATA" and device(t) == "boom" and
                             any(m["name"] == "Impact/id" for m in decode_payload(p)["metrics"])
                             for _, t, p in host.messages()) >= 1, 60, "no impact DDATA within 60 s of strikes")
        first = host.messages()
        ours = check_session(first, "first session")
        nbirth = ours[0][2]
        names = {m["name"]: m for m in nbirth["metrics"]}
        check(names.get("bdSeq", {}).get("datatype") == 4 and names["bdSeq"]["value"] == 0,
              f"NBIRTH bdSeq {names.get('bdSeq')}")
        check(names.get("Node Control/Rebirth", {}).get("value") is False, "NBIRTH lacks Node Control/Rebirth false")
        births = {device(t): p for _, t, p in ours if kind(t) == "DBIRTH"}
        check(set(births) == set(DEVICES), f"DBIRTH of {sorted(births)}")
        for dev, p in births.items():
            for m in p["metrics"]:
                check(m["name"] and m["datatype"] in DATATYPES, f"DBIRTH {dev}: metric {m}")
        boom = {m["name"]: m for m in births["boom"]["metrics"]}
        check(boom["Pose/q2 lift"]["datatype"] == 10 and boom["Pose/q2 lift"]["props"].get("engUnit") == "deg",
              f"DBIRTH boom Pose/q2 lift: {boom['Pose/q2 lift']}")
        check(boom["Impact/id"]["datatype"] == 8, "DBIRTH boom: Impact/id is not UInt64")
        unit1 = {m["name"]: m for m in births["unit1"]["metrics"]}
        check(unit1["rate"]["props"].get("engUnit") == "Hz" and unit1["serial"]["datatype"] == 7,
              f"DBIRTH unit1: {unit1.get('rate')} {unit1.get('serial')}")
        # The pose at the rate, near the ECU's reference.
        poses = [(p["timestamp"], {m["name"]: m["value"] for m in p["metrics"]}) for _, t, p in ours
                 if kind(t) == "DDATA" and device(t) == "boom"
                 and any(m["name"] == "Pose/q2 lift" for m in p["metrics"])]
        ts = [t for t, _ in poses[-30:]]
        rate = 1e3 * (len(ts) - 1) / (ts[-1] - ts[0])
        check((0.3 if sanitized else 0.6) * pose_hz <= rate <= 1.2 * pose_hz, f"boom DDATA at {rate:.1f} Hz")
        ref = ecu_reference(ecu_log)
        check(len(ref) > 100, "the ECU log holds no reference")
        last = poses[-1][1]
        check(abs(last["Pose/q2 lift"] - ref[-1][1]) < 10 and abs(last["Pose/q3 transfer"] - ref[-1][2]) < 10,
              f"DDATA q2 {last['Pose/q2 lift']:.1f} q3 {last['Pose/q3 transfer']:.1f} deg, ECU {ref[-1][1]:.1f} "
              f"{ref[-1][2]:.1f}")
        impact_ids = [next(m["value"] for m in p["metrics"] if m["name"] == "Impact/id") for _, t, p in ours
                      if kind(t) == "DDATA" and any(m["name"] == "Impact/id" for m in p["metrics"])]
        check(impact_ids == list(range(1, len(impact_ids) + 1)), f"impact ids {impact_ids}")

        # 3. Rebirth on request.
        n_before = len(host.messages())
        host.publish(f"spBv1.0/{GROUP}/NCMD/{CRANE}", rebirth_command())
        wait_for(lambda: any(kind(t) == "NBIRTH" for _, t, _ in host.messages()[n_before:]), 20,
                 "no NBIRTH after the NCMD rebirth")
        time.sleep(1.0)
        after = host.messages()[n_before:]
        start_i = next(i for i, (_, t, _) in enumerate(after) if kind(t) == "NBIRTH")
        reborn = check_session(after[start_i:], "after the rebirth")
        check({m["name"]: m["value"] for m in reborn[0][2]["metrics"]}["bdSeq"] == 0,
              "the rebirth changed bdSeq (same connection)")
        check({device(t) for _, t, _ in reborn if kind(t) == "DBIRTH"} == set(DEVICES), "the rebirth lacks DBIRTHs")

        # 4. The primary host offline: NDEATH (bdSeq 0), a new connection; online again: bdSeq 1.
        n_before = len(host.messages())
        host.state(False)
        wait_for(lambda: any(kind(t) == "NDEATH" for _, t, _ in host.messages()[n_before:]), 20,
                 "no NDEATH after the host went offline")
        death = next(decode_payload(p) for _, t, p in host.messages()[n_before:] if kind(t) == "NDEATH")
        check({m["name"]: m["value"] for m in death["metrics"]}.get("bdSeq") == 0, f"NDEATH {death}")
        time.sleep(1.5)
        check(not any(kind(t) == "NBIRTH" for _, t, _ in host.messages()[n_before:]), "NBIRTH while the host is offline")
        n_before = len(host.messages())
        host.state(True)
        wait_for(lambda: any(kind(t) == "NBIRTH" for _, t, _ in host.messages()[n_before:]), 30,
                 "no NBIRTH after the host came back")
        time.sleep(1.0)
        again = check_session(host.messages()[n_before:], "second connection")
        check({m["name"]: m["value"] for m in again[0][2]["metrics"]}["bdSeq"] == 1, "bdSeq not 1 on the reconnection")

        # 5. The client dies: the broker sends its will.
        n_before = len(host.messages())
        client.send_signal(signal.SIGKILL)
        client.wait()
        wait_for(lambda: any(kind(t) == "NDEATH" for _, t, _ in host.messages()[n_before:]), scaled(30),
                 "the broker delivered no NDEATH after SIGKILL (keepalive 10 s)")
        will = next(decode_payload(p) for _, t, p in host.messages()[n_before:] if kind(t) == "NDEATH")
        check({m["name"]: m["value"] for m in will["metrics"]}.get("bdSeq") == 1, f"the will's bdSeq: {will}")
        check(will["seq"] is None, "NDEATH carries a seq")

        # The CAN stream: standard messages decoded from the SPN definitions.
        frames = []
        for line in open(can_out):
            m = re.match(r"\((\d+\.\d+)\) \S+ ([0-9A-F]{8})#([0-9A-F]*)$", line.strip())
            check(m, f"not a candump line: {line!r}")
            frames.append((float(m.group(1)), int(m.group(2), 16), bytes.fromhex(m.group(3))))
        claims = [(i & 0xFF, d) for _, i, d in frames if (i >> 8) & 0x3FFFF == 0xEEFF]
        check(sorted(sa for sa, _ in claims[:4]) == [0xB0, 0xB1, 0xB2, 0xB3] and len({d for _, d in claims}) == 4,
              f"address claims {[(hex(sa), d.hex()) for sa, d in claims]}")
        first_claims = max(k for k, (_, i, _) in enumerate(frames) if (i >> 8) & 0x3FFFF == 0xEEFF and k < 4)
        check(first_claims == 3, "a message went before the four claims")
        ref_t = [r[0] for r in ref]

        def ref_at(t):
            import bisect
            k = min(max(bisect.bisect_left(ref_t, t), 1), len(ref) - 1)
            return ref[k]

        summary = []
        for sa, unit in ((0xB1, 4), (0xB2, 3), (0xB3, 2)):
            ssi2 = [(t, d) for t, i, d in frames if i == (0x0CF02900 | sa)]
            ari = [(t, d) for t, i, d in frames if i == (0x0CF02A00 | sa)]
            accs = [(t, d) for t, i, d in frames if i == (0x0CF02D00 | sa)]
            check(len(ssi2) > 100 and abs(len(ari) - len(ssi2)) <= 1 and abs(len(accs) - len(ssi2)) <= 1,
                  f"0x{sa:02X}: {len(ssi2)} SSI2, {len(ari)} ARI, {len(accs)} ACCS")
            gaps = sorted(b[0] - a[0] for a, b in zip(ssi2, ssi2[1:]))
            check(abs(gaps[len(gaps) // 2] - 1 / can_hz) < 0.3 / can_hz, f"0x{sa:02X}: SSI2 every {gaps[len(gaps)//2]:.4f} s")
            pitch_err, rolls, fom = [], [], set()
            for t, d in ssi2:
                pitch = spn(d, 1, 3, 1 / 32768, -250)
                roll = spn(d, 4, 3, 1 / 32768, -250)
                fom.add((bits(d, 7, 3, 2), bits(d, 7, 7, 2)))
                if pitch is None or roll is None:
                    continue
                _, q2, q3 = ref_at(t)
                expected = q2 if unit == 4 else q2 + q3 + 90
                pitch_err.append(abs(pitch - expected))
                rolls.append(abs(roll))
            check(len(pitch_err) > 100, f"0x{sa:02X}: pitch not available")
            pitch_err.sort()
            rolls.sort()
            check(pitch_err[len(pitch_err) // 2] < 3.0, f"0x{sa:02X} (unit {unit}): median pitch error "
                  f"{pitch_err[len(pitch_err) // 2]:.2f} deg against the ECU's")
            # The chassis is level; the roll carries the clamp's misalignment
            # across the boom (the simulator's up to 4 deg per axis), which no
            # calibration of the project measures yet.
            check(rolls[len(rolls) // 2] < 5.0, f"0x{sa:02X}: median |roll| {rolls[len(rolls) // 2]:.2f} deg")
            check((0, 0) in fom, f"0x{sa:02X}: figures of merit {fom} (never fully functional)")
            g = sorted(math.sqrt(sum(spn(d, b, 2, 0.01, -320) ** 2 for b in (1, 3, 5))) for _, d in accs)
            check(abs(g[len(g) // 2] - 9.81) < 1.2,  # no IMU calibration here (pose.json only): up to 7 % off
                  f"0x{sa:02X}: median |acceleration| {g[len(g) // 2]:.2f} m/s^2")
            summary.append(f"0x{sa:02X} unit {unit}: {len(ssi2)} SSI2, median |pitch error| "
                           f"{pitch_err[len(pitch_err) // 2]:.2f} deg, median |roll| {rolls[len(rolls) // 2]:.2f} deg, "
                           f"median |a| {g[len(g) // 2]:.2f} m/s^2")
            w = sorted(abs(spn(d, 1, 2, 1 / 128, -250)) for _, d in ari)
            check(w[len(w) // 2] < 30, f"0x{sa:02X}: median |pitch rate| {w[len(w) // 2]:.1f} deg/s")
        print(f"standard outputs: {len(ours)} Sparkplug messages in the first session, impacts {impact_ids[-1]}, "
              f"{len(frames)} CAN frames; " + "; ".join(summary))
        return 0
    except Failure as e:
        print(f"FAIL: {e}", file=sys.stderr)
        for name in ("client.log", "mosquitto.log", "sim.log"):
            p = os.path.join(tmp, name)
            if os.path.exists(p):
                print(f"--- {name}:\n" + open(p, errors="replace").read()[-1500:], file=sys.stderr)
        return 1
    finally:
        if host:
            host.proc.terminate()
        stop_processes(procs)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
