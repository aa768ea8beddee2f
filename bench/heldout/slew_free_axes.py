#!/usr/bin/env python3
"""Each boom unit's joint axis three ways, from a crane folder's calibration drive.

    slew_free_axes.py DIR [--truth]

DIR is a folder in crane-dev's layout (shared/crane-dev/README.md). Over
0.25 s windows of motion/cal.tsv the raw gyro's integral is regressed on
the ECU's turns (motion/cal_can.log; --truth: motion/cal_truth.csv):

- fixed slew: [dq_joint, dq_slew, T], one slew direction in the unit's
  frame (calib pose's gyro fit before the tenth stop);
- turning slew: [dq_joint, dq_slew cos(theta - theta0), dq_slew
  sin(theta - theta0), T], the vertical turning in the unit's frame with
  its joint angle theta (calib pose's fit now, gyro_axes.hpp);
- slew-free: [dq_joint, T] over the windows in which the slew turned less
  than 0.0005 rad, which needs no model of the slew at all.

Prints, per unit 2, 3, 4, the angle between each fit's joint axis and the
slew-free one (deg). Diagnosis only: no command of boomsense reads it.
Exit 1 with one line when an input is missing or holds no usable row.
"""
import argparse
import os
import sys
import tomllib

import numpy as np

from session_facts import Bad, read_ecu


def fail(msg):
    print('slew_free_axes.py: error: %s' % msg, file=sys.stderr)
    sys.exit(1)


def read_reference(d, truth):
    """(time_s, q1 unwrapped, q2, q3) rows."""
    if truth:
        t = np.genfromtxt(os.path.join(d, 'motion/cal_truth.csv'), delimiter=',', names=True)
        rows = np.column_stack([t['time_s'], t['q1'], t['q2'], t['q3']])
    else:
        try:
            rows = np.array(read_ecu(os.path.join(d, 'motion/cal_can.log')))
        except Bad as e:
            fail(str(e))
    if len(rows) < 10:
        fail('%s: fewer than 10 reference rows' % d)
    rows[:, 1] = np.unwrap(rows[:, 1])
    return rows


def axes(d, unit, serial, ref):
    raw = np.loadtxt(os.path.join(d, 'motion/cal.tsv'), comments='#', dtype=np.int64)
    r = raw[raw[:, 7] == serial]
    if len(r) < 1000:
        fail('%s: fewer than 1000 rows of unit %d (serial %d)' % (os.path.join(d, 'motion/cal.tsv'), unit, serial))
    ts = r[:, 10] + r[:, 11] * 1e-6
    g = r[:, 3:6].astype(float)
    cg = np.vstack([np.zeros(3), np.cumsum(g[1:] * np.diff(ts)[:, None], axis=0)])
    theta_ref = ref[:, 2] if unit == 4 else ref[:, 2] + ref[:, 3]
    idx = np.searchsorted(ts, np.arange(ts[0] + 0.5, ts[-1] - 0.5, 0.25))
    x, y = [], []
    for a, b in zip(idx[:-1], idx[1:]):
        if b - a < 10:
            continue
        ta, tb = ts[a], ts[b - 1]
        th0, th1 = np.interp([ta, tb], ref[:, 0], theta_ref)
        s = np.diff(np.interp([ta, tb], ref[:, 0], ref[:, 1]))[0]
        x.append([th1 - th0, s, 0.5 * (th0 + th1), tb - ta])
        y.append(cg[b - 1] - cg[a])
    dj, s, th, t = np.array(x).T
    y = np.array(y)
    theta0 = np.arctan2((abs(s) * np.sin(th)).sum(), (abs(s) * np.cos(th)).sum())

    def joint_axis(columns, rows):
        u = np.linalg.lstsq(np.column_stack(columns), y[rows], rcond=None)[0][0]
        return u / np.linalg.norm(u)

    every = np.ones(len(s), bool)
    still = np.abs(s) < 0.0005
    fixed = joint_axis([dj, s, t], every)
    turning = joint_axis([dj, s * np.cos(th - theta0), s * np.sin(th - theta0), t], every)
    free = joint_axis([dj[still], t[still]], still)
    angle = lambda u: np.degrees(np.arccos(min(1.0, abs(float(u @ free)))))
    return angle(fixed), angle(turning), int(still.sum())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('dir')
    ap.add_argument('--truth', action='store_true', help='the true joints instead of the ECU (simulated cranes)')
    a = ap.parse_args()
    for f in ('crane.toml', 'motion/cal.tsv', 'motion/cal_truth.csv' if a.truth else 'motion/cal_can.log'):
        if not os.path.isfile(os.path.join(a.dir, f)):
            fail('%s: missing' % os.path.join(a.dir, f))
    with open(os.path.join(a.dir, 'crane.toml'), 'rb') as f:
        units = {int(k): int(v) for k, v in tomllib.load(f).get('units', {}).items()}
    ref = read_reference(a.dir, a.truth)
    print('unit  fixed slew  turning slew  (deg from the slew-free axis; windows without slew)')
    for unit in (2, 3, 4):
        if unit not in units:
            fail('%s: [units] lacks unit %d' % (os.path.join(a.dir, 'crane.toml'), unit))
        fixed, turning, n = axes(a.dir, unit, units[unit], ref)
        print('%4d  %10.2f  %12.2f  (%d)' % (unit, fixed, turning, n))
    return 0


if __name__ == '__main__':
    sys.exit(main())
