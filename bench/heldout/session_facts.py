#!/usr/bin/env python3
"""What a crane's sessions give the ECU flow to start from, for reading its figures.

    session_facts.py DIR

DIR is a folder in crane-dev's layout (shared/crane-dev/README.md). Prints one
line

    FACTS ecu_lift_mean=.. ecu_lift_rmse=.. ecu_transfer_mean=.. ecu_transfer_rmse=..
          ecu_rests=N temp_change_u3=.. temp_change_u4=.. temp_change_u5=..

- ecu_*: the ECU's own error (CAN log minus truth, deg) at the evaluation
  drive's rests: q1..q3 still (under 1e-4 rad/s) over the 0.2 s before the
  frame and the 0.05 s after it, so that the ECU's filter and delay have
  let the motion go. `calib pose --can`
  fits the units to the ECU, so these are the part of the ECU flow's error
  that the reference itself brings; the levels flow does not have it.
- temp_change_uK: unit K's mean temperature in the evaluation drive minus
  that in the calibration drive (deg C; K = 3, 4, 5, the units the joint
  angles use). The pose calibration is fitted at the calibration drive's
  temperatures; at others only `calib imu`'s temperature table carries it.

The ECU frame is INTERFACES.md section 3's (id 0x0CFF1080, q1..q3 int16 LE
1e-4 rad); a crane.toml with a reference layout of its own ([can.reference],
docs/can.md) is refused. Exit 1 with one line naming the file (and line)
when an input is missing, malformed or holds no usable row.
"""

import argparse
import math
import os
import sys
import tomllib

REFERENCE_ID = '0CFF1080'
REST_RATE_RADPS = 1e-4
REST_BEFORE_S, REST_AFTER_S = 0.2, 0.05


class Bad(Exception):
    pass


def read_truth(path):
    rows = []
    with open(path) as f:
        header = f.readline().strip()
        if header != 'time_s,q1,q2,q3,q4':
            raise Bad('%s: header %r, expected time_s,q1,q2,q3,q4' % (path, header))
        for n, line in enumerate(f, 2):
            if not line.strip() or line.startswith('#'):
                continue
            p = line.strip().split(',')
            if len(p) != 5:
                raise Bad('%s:%d: %d fields, expected 5' % (path, n, len(p)))
            try:
                rows.append([float(x) for x in p])
            except ValueError:
                raise Bad('%s:%d: a field that is not a number' % (path, n)) from None
    if len(rows) < 3:
        raise Bad('%s: fewer than 3 rows' % path)
    return rows


def read_ecu(path):
    """(time_s, q1, q2, q3) of each reference frame of a candump -l log."""
    out = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            p = line.split()
            if len(p) < 3 or '#' not in p[2]:
                continue
            ident, data = p[2].split('#', 1)
            if ident.upper() != REFERENCE_ID:
                continue
            try:
                if len(data) < 12:
                    raise ValueError
                b = bytes.fromhex(data[:16])
                stamp = float(p[0].strip('()'))
            except ValueError:
                raise Bad('%s:%d: a reference frame that does not decode: %s' % (path, n, p[2])) from None
            q = [int.from_bytes(b[i:i + 2], 'little', signed=True) * 1e-4 for i in (0, 2, 4)]
            out.append((stamp, q[0], q[1], q[2]))
    if not out:
        raise Bad('%s: no frame with id %s' % (path, REFERENCE_ID))
    return out


def ecu_error_at_rests(ecu, truth, where):
    """Mean and RMS of ECU - truth (deg) for q2 and q3 at the rests."""
    t = [r[0] for r in truth]
    moving = [True] * len(truth)
    for i in range(1, len(truth) - 1):
        dt = t[i + 1] - t[i - 1]
        if dt <= 0:
            continue
        moving[i] = any(abs(truth[i + 1][k] - truth[i - 1][k]) / dt >= REST_RATE_RADPS for k in (1, 2, 3))
    # The time of the last truth sample that moved, at or before each sample.
    last_move = []
    for i in range(len(t)):
        last_move.append(t[i] if moving[i] else (last_move[-1] if last_move else t[0]))
    next_move = [0.0] * len(t)
    for i in range(len(t) - 1, -1, -1):
        next_move[i] = t[i] if moving[i] else (next_move[i + 1] if i + 1 < len(t) else t[-1])
    e2, e3 = [], []
    j = 0
    for ts, _, q2, q3 in ecu:
        while j + 1 < len(t) and t[j + 1] <= ts:
            j += 1
        if j + 1 >= len(t) or ts < t[0]:
            continue
        if ts - last_move[j] < REST_BEFORE_S or next_move[j + 1] - ts < REST_AFTER_S:
            continue
        w = (ts - t[j]) / (t[j + 1] - t[j])
        tq2 = truth[j][2] + w * (truth[j + 1][2] - truth[j][2])
        tq3 = truth[j][3] + w * (truth[j + 1][3] - truth[j][3])
        e2.append(math.degrees(q2 - tq2))
        e3.append(math.degrees(q3 - tq3))
    if not e2:
        raise Bad('%s: no ECU frame at a rest of the evaluation drive' % where)

    def stats(e):
        return sum(e) / len(e), math.sqrt(sum(x * x for x in e) / len(e))
    return stats(e2), stats(e3), len(e2)


def unit_serials(path):
    """Unit number -> serial (as the recordings write it) from crane.toml's [units]."""
    try:
        with open(path, 'rb') as f:
            crane = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise Bad('%s: %s' % (path, e)) from None
    can = crane.get('can', {})
    if isinstance(can, dict) and 'reference' in can:
        raise Bad('%s: a [can.reference] layout of its own (this script reads the contract layout only)' % path)
    units = {}
    for key, serial in crane.get('units', {}).items():
        try:
            units[int(key)] = str(serial)
        except ValueError:
            raise Bad('%s: [units] key %r is not a unit number' % (path, key)) from None
    if not all(k in units for k in (3, 4, 5)):
        raise Bad('%s: [units] lacks unit 3, 4 or 5' % path)
    return units


def mean_temperatures(path, serials):
    """Mean temperature (deg C, MPU-6050: raw / 340 + 36.53) per serial."""
    s, n = {x: 0.0 for x in serials}, {x: 0 for x in serials}
    with open(path) as f:
        for k, line in enumerate(f, 1):
            if line.startswith('#'):
                continue
            p = line.split()
            if len(p) != 13 or p[7] not in s:
                continue
            try:
                s[p[7]] += int(p[6]) / 340.0 + 36.53
            except ValueError:
                raise Bad('%s:%d: a temperature that is not an integer' % (path, k)) from None
            n[p[7]] += 1
    missing = [x for x in serials if n[x] == 0]
    if missing:
        raise Bad('%s: no row of serial %s' % (path, missing[0]))
    return {x: s[x] / n[x] for x in serials}


def main():
    ap = argparse.ArgumentParser(description='The facts of one crane folder that its figures depend on.')
    ap.add_argument('dir', metavar='DIR', help='a crane folder in crane-dev\'s layout')
    d = ap.parse_args().dir
    try:
        for f in ('crane.toml', 'motion/eval_truth.csv', 'motion/eval_can.log', 'motion/cal.tsv', 'motion/eval.tsv'):
            if not os.path.isfile(os.path.join(d, f)):
                raise Bad('%s: missing' % os.path.join(d, f))
        units = unit_serials(os.path.join(d, 'crane.toml'))
        (m2, r2), (m3, r3), n = ecu_error_at_rests(read_ecu(os.path.join(d, 'motion/eval_can.log')),
                                                   read_truth(os.path.join(d, 'motion/eval_truth.csv')),
                                                   os.path.join(d, 'motion/eval_can.log'))
        serials = [units[k] for k in (3, 4, 5)]
        cal = mean_temperatures(os.path.join(d, 'motion/cal.tsv'), serials)
        ev = mean_temperatures(os.path.join(d, 'motion/eval.tsv'), serials)
    except (Bad, OSError) as e:
        print('session_facts.py: error: %s' % e, file=sys.stderr)
        return 1
    change = ' '.join('temp_change_u%d=%+.1f' % (k, ev[units[k]] - cal[units[k]]) for k in (3, 4, 5))
    print('FACTS ecu_lift_mean=%.3f ecu_lift_rmse=%.3f ecu_transfer_mean=%.3f ecu_transfer_rmse=%.3f ecu_rests=%d %s'
          % (m2, r2, m3, r3, n, change))
    return 0


if __name__ == '__main__':
    sys.exit(main())
