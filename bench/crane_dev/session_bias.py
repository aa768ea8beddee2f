#!/usr/bin/env python3
"""Does each unit's accelerometer bias move from session to session? (issue 22)

    session_bias.py --data DIR --calib C [--replay BIN --work W --sigma S [S ...]]

DIR is a folder in crane-dev's layout (shared/crane-dev/README.md), C the
directory `calib imu` wrote for it (crane_eval.py --work W keeps it as
W/calib). The script applies C's accelerometer model (knots, cross-axis terms;
docs/calibration.md) to every rest of every session and prints, per unit and
session, the mean and spread of |a| - g over the rests: zero where `calib imu`
carries over, the same non-zero value in every session where its model misses
something of the attitude or temperature, and a value that changes from
session to session where the bias itself moves between power-ons (a unit at
the same attitude and temperature in two sessions shows it plainly).

A rest: the unit's gyro (less calib imu's bias), averaged over 0.5 s, below
0.01 rad/s for at least 2 s; its value is the mean of the calibrated
accelerometer over it. The temperature is smoothed over 1 s.

--replay runs the experiment behind docs/pose.md's "What falls short": per
session and unit, a bias shift db estimated from that session's own rests
(|m_i - db| = g, linearised: u_i . db = |m_i| - g, with a prior N(0, S^2) per
axis and 5 mm/s^2 per rest), added to C's biases; `calib pose --can` on the
calibration drive with the shifted calibration, `replay` of the evaluation
drive with its own shift, and the lift / transfer error against
motion/eval_truth.csv (RMSE and mean, deg). S = 0 is C unchanged. It uses
every rest of a session, so it is an offline bound, not what a causal
estimator would reach.

Standard library and numpy. Not a ctest test: a diagnostic. Exit 1 with one
line naming the file when an input is missing or malformed."""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'heldout'))
import session_facts  # noqa: E402  (unit_serials, Bad)

G = 9.81  # the calibration files' gravity_mps2 is read where present
ACCEL_LSB, GYRO_LSB, TEMP_LSB = 4096.0, 65.5, 340.0  # INTERFACES.md section 1 (+-8 g, +-500 deg/s)
SESSIONS = ['motion/cal.tsv', 'motion/eval.tsv', 'impacts/cal.tsv', 'impacts/eval.tsv']
REST_RATE_RADPS, REST_MIN_S = 0.01, 2.0
REST_NOISE_MPS2 = 0.005


def fail(msg):
    print(f'session_bias: error: {msg}', file=sys.stderr)
    sys.exit(1)


class Calibration:
    def __init__(self, path):
        try:
            with open(path) as f:
                d = json.load(f)
            knots = d['knots']
            self.t = np.array([k['temp_degC'] for k in knots], float)
            self.b = np.array([k['accel_bias_mps2'] for k in knots], float)
            self.g = np.array([k['accel_gain'] for k in knots], float)
            self.gb = np.array([k['gyro_bias_radps'] for k in knots], float)
            c = d.get('accel_cross', [0.0, 0.0, 0.0])
            self.gravity = float(d.get('gravity_mps2', G))
        except (OSError, ValueError, KeyError, TypeError) as e:
            fail(f'{path}: not a calibration file ({e})')
        if len(self.t) == 0 or self.b.shape != (len(self.t), 3):
            fail(f'{path}: no knots')
        self.C = np.array([[1.0, c[0], c[1]], [0.0, 1.0, c[2]], [0.0, 0.0, 1.0]])
        self.doc = d

    def _at(self, table, temp):
        tc = np.clip(temp, self.t[0], self.t[-1])
        return np.stack([np.interp(tc, self.t, table[:, i]) for i in range(3)], 1)

    def accel(self, scaled, temp):
        return ((scaled - self._at(self.b, temp)) / self._at(self.g, temp)) @ self.C.T

    def gyro(self, scaled, temp):
        return scaled - self._at(self.gb, temp)


def box(x, n):
    n = max(1, int(n))
    return np.convolve(x, np.ones(n) / n, mode='same')


def read_rows(path, serials):
    """Per serial: (recv time s, scaled accel m/s^2, scaled gyro rad/s, temperature degC)."""
    cols = {s: [] for s in serials}
    try:
        with open(path) as f:
            for k, line in enumerate(f, 1):
                if line.startswith('#'):
                    continue
                p = line.split()
                if len(p) != 13:
                    fail(f'{path}:{k}: expected 13 columns, found {len(p)}')
                if p[7] in cols:
                    cols[p[7]].append(p)
    except OSError as e:
        fail(f'{path}: {e.strerror or e}')
    out = {}
    for s, rows in cols.items():
        if len(rows) < 100:
            continue
        try:
            a = np.array(rows, dtype=np.int64)
        except ValueError:
            fail(f'{path}: a non-integer field in a row of serial {s}')
        t = a[:, 10] + a[:, 11] * 1e-6
        out[s] = (t, a[:, 0:3] / ACCEL_LSB * G, np.radians(a[:, 3:6] / GYRO_LSB), a[:, 6] / TEMP_LSB + 36.53)
    return out


def rests(t, acc, gyr, temp, cal):
    """(mid time, mean calibrated accel, mean temperature) of each rest."""
    rate = (len(t) - 1) / max(t[-1] - t[0], 1e-9)
    temp = box(temp, rate * 1.0)
    w = cal.gyro(gyr, temp)
    wn = np.linalg.norm(np.stack([box(w[:, i], rate * 0.5) for i in range(3)], 1), axis=1)
    a = cal.accel(acc, temp)
    still = wn < REST_RATE_RADPS
    edge = int(rate * 1.0)
    still[:edge] = False
    still[-edge:] = False
    out = []
    idx = np.flatnonzero(still)
    if len(idx) == 0:
        return out
    breaks = np.flatnonzero(np.diff(idx) > 1)
    for s0, e0 in zip(np.r_[idx[0], idx[breaks + 1]], np.r_[idx[breaks], idx[-1]]):
        if t[e0] - t[s0] < REST_MIN_S:
            continue
        out.append((0.5 * (t[s0] + t[e0]), a[s0:e0 + 1].mean(0), temp[s0:e0 + 1].mean()))
    return out


def bias_shift(means, gravity, sigma):
    """Ridge least squares of u_i . db = |m_i| - g over a session's rests."""
    if sigma <= 0.0 or len(means) == 0:
        return np.zeros(3)
    u = np.array([m / np.linalg.norm(m) for m in means])
    r = np.array([np.linalg.norm(m) - gravity for m in means])
    h = u.T @ u / REST_NOISE_MPS2**2 + np.eye(3) / sigma**2
    return np.linalg.solve(h, u.T @ r / REST_NOISE_MPS2**2)


def table(data, calib, units):
    print('|a| - g at the rests, mm/s^2 (mean, sd over the rests, n; mean temperature degC)')
    print('%-6s %-9s ' % ('unit', 'serial') + ' '.join('%-30s' % s for s in SESSIONS))
    spreads = []
    for unit, serial in sorted(units.items()):
        cal = calib[serial]
        line = '%-6d %-9s ' % (unit, serial)
        means = []
        for s in SESSIONS:
            if serial not in data[s]:
                line += '%-30s ' % '--'
                continue
            r = rests(*data[s][serial], cal)
            if not r:
                line += '%-30s ' % 'no rest'
                continue
            e = np.array([np.linalg.norm(m) - cal.gravity for _, m, _ in r]) * 1000.0
            temp = np.mean([x[2] for x in r])
            means.append(e.mean())
            line += '%-30s ' % ('%+6.1f sd %4.1f n=%-2d T %4.1f' % (e.mean(), e.std(), len(e), temp))
        if len(means) >= 2:
            spreads.append(np.std(means))
        print(line)
    if spreads:
        print('session-to-session spread of the mean (RMS over units): %.1f mm/s^2' % math.sqrt(np.mean(np.square(spreads))))


def shifted_calibration(dst, calib, session_rows, sigma):
    os.makedirs(dst, exist_ok=True)
    for serial, cal in calib.items():
        d = json.loads(json.dumps(cal.doc))
        db = np.zeros(3)
        if serial in session_rows:
            r = rests(*session_rows[serial], cal)
            if len(r) >= 2:
                db = bias_shift([m for _, m, _ in r], cal.gravity, sigma)
        dbu = np.linalg.solve(cal.C, db)  # in the gain-scaled frame before C
        for k in d['knots']:
            k['accel_bias_mps2'] = list(np.array(k['accel_bias_mps2']) + np.array(k['accel_gain']) * dbu)
        with open(os.path.join(dst, 'imu-%s.json' % serial), 'w') as f:
            json.dump(d, f, indent=1)


def run(argv):
    r = subprocess.run(argv, capture_output=True, text=True)
    if r.returncode != 0:
        fail('%s failed (exit %d): %s' % (' '.join(argv[:3]), r.returncode, (r.stderr.strip().splitlines() or [''])[-1]))


def score(angles, truth):
    a = np.genfromtxt(angles, delimiter=',', names=True)
    tr = np.loadtxt(truth, delimiter=',', skiprows=1)
    m = (a['time_s'] >= tr[0, 0]) & (a['time_s'] <= tr[-1, 0])
    if m.sum() == 0:
        fail(f'{angles}: no output inside the truth')
    t = a['time_s'][m]
    e2 = a['q2_deg'][m] - np.degrees(np.interp(t, tr[:, 0], tr[:, 2]))
    e3 = a['q3_deg'][m] - np.degrees(np.interp(t, tr[:, 0], tr[:, 3]))
    e3 = (e3 + 180.0) % 360.0 - 180.0
    return [math.sqrt(np.mean(e2**2)), e2.mean(), math.sqrt(np.mean(e3**2)), e3.mean()]


def experiment(args, data, calib):
    d = args.data
    print('\nper-session bias shift from the session\'s own rests (docs above); eval drive against its truth, deg')
    print('%-10s %8s %8s %8s %8s' % ('sigma', 'lift', 'mean', 'transfer', 'mean'))
    for sigma in args.sigma:
        w = os.path.join(args.work, 'sigma_%g' % sigma)
        shutil.rmtree(w, ignore_errors=True)
        cal_dir, eval_dir = os.path.join(w, 'cal'), os.path.join(w, 'eval')
        shifted_calibration(cal_dir, calib, data['motion/cal.tsv'], sigma)
        run([args.replay, 'calib', 'pose', '--config', os.path.join(d, 'crane.toml'), '--calib', cal_dir, '--can',
             os.path.join(d, 'motion/cal_can.log'), os.path.join(d, 'motion/cal.tsv')])
        shifted_calibration(eval_dir, calib, data['motion/eval.tsv'], sigma)
        shutil.copy(os.path.join(cal_dir, 'pose.json'), os.path.join(eval_dir, 'pose.json'))
        angles = os.path.join(w, 'A.csv')
        run([args.replay, 'replay', '--config', os.path.join(d, 'crane.toml'), '--calib', eval_dir, '--angles', angles,
             os.path.join(d, 'motion/eval.tsv')])
        s = score(angles, os.path.join(d, 'motion/eval_truth.csv'))
        print('%-10s %8.3f %+8.3f %8.3f %+8.3f' % ('%g m/s^2' % sigma, *s))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--data', required=True)
    p.add_argument('--calib', required=True)
    p.add_argument('--replay', help='the boomsense binary: run the experiment too')
    p.add_argument('--work', default='session_bias_work')
    p.add_argument('--sigma', type=float, nargs='+', default=[0.0, 0.01, 0.02])
    args = p.parse_args()
    try:
        units = session_facts.unit_serials(os.path.join(args.data, 'crane.toml'))
    except (OSError, session_facts.Bad) as e:
        fail(str(e))
    calib = {s: Calibration(os.path.join(args.calib, 'imu-%s.json' % s)) for s in units.values()}
    data = {s: read_rows(os.path.join(args.data, s), set(units.values())) for s in SESSIONS}
    table(data, calib, units)
    if args.replay:
        experiment(args, data, calib)


if __name__ == '__main__':
    main()
