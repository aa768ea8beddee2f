#!/usr/bin/env python3
"""Checks that a `boomsense sim --programme dataset` folder is complete.

    check_dataset.py DIR

Every file of crane-dev's layout (shared/crane-dev/README.md) is there and
non-empty; the recordings hold about 6 units x 1 kHz over their truth's
duration (7 units in the calibration poses); each row has 13 fields; the
truth and reference files have their headers; the operator's notes list
exactly the truth's strikes on the boom. Prints one line `complete DIR ...`
and exits 0, or `incomplete DIR: reason` and exits 1.
"""

import argparse
import os
import sys

LAYOUT = ['crane.toml'] + ['calib/pose_%d.tsv' % k for k in range(1, 9)] + [
    'motion/cal.tsv', 'motion/cal_can.log', 'motion/cal_levels.csv', 'motion/cal_truth.csv',
    'motion/eval.tsv', 'motion/eval_can.log', 'motion/eval_truth.csv',
    'impacts/cal.tsv', 'impacts/cal_ref.csv', 'impacts/cal_truth.csv',
    'impacts/eval.tsv', 'impacts/eval_ref.csv', 'impacts/eval_truth.csv']


class Incomplete(Exception):
    pass


def recording(path):
    """(rows, distinct serials, first and last receive time) of a recording."""
    rows, serials, t0, t1 = 0, set(), None, None
    with open(path) as f:
        for line in f:
            if line.startswith('#'):
                continue
            p = line.split()
            if len(p) != 13:
                raise Incomplete('%s: a row with %d fields (a cut-off file?)' % (path, len(p)))
            rows += 1
            serials.add(p[7])
            t = int(p[10]) + int(p[11]) * 1e-6
            t0 = t if t0 is None else min(t0, t)
            t1 = t if t1 is None else max(t1, t)
    if rows == 0:
        raise Incomplete('%s: no rows' % path)
    return rows, serials, t0, t1


def csv_rows(path, header):
    with open(path) as f:
        lines = f.read().splitlines()
    if not lines or lines[0] != header:
        raise Incomplete('%s: header is not %s' % (path, header))
    return [l.split(',') for l in lines[1:] if l.strip()]


def check(d):
    for rel in LAYOUT:
        p = os.path.join(d, rel)
        if not os.path.isfile(p) or os.path.getsize(p) == 0:
            raise Incomplete('%s missing or empty' % rel)
    units = sum(1 for l in open(os.path.join(d, 'crane.toml')) if '=' in l and l.split('=')[0].strip().isdigit())
    if units != 6:
        raise Incomplete('crane.toml maps %d units, not 6' % units)
    frames = 0
    for rel in ['calib/pose_%d.tsv' % k for k in range(1, 9)]:
        rows, serials, t0, t1 = recording(os.path.join(d, rel))
        if rows < 0.98 * len(serials) * 1000 * (t1 - t0) or len(serials) < 6:
            raise Incomplete('%s: %d rows of %d units over %.1f s' % (rel, rows, len(serials), t1 - t0))
        frames += rows
    for name in ('cal', 'eval'):
        truth = csv_rows(os.path.join(d, 'motion', name + '_truth.csv'), 'time_s,q1,q2,q3,q4')
        span = float(truth[-1][0]) - float(truth[0][0])
        rows, serials, _, _ = recording(os.path.join(d, 'motion', name + '.tsv'))
        if len(serials) != 6 or rows < 0.98 * 6000 * span:
            raise Incomplete('motion/%s.tsv: %d rows of %d units for a %.1f s drive' % (name, rows, len(serials), span))
        ecu = sum(1 for l in open(os.path.join(d, 'motion', name + '_can.log')) if ' can0 0CFF1080#' in l)
        if ecu < 0.9 * 100 * span:
            raise Incomplete('motion/%s_can.log: %d ECU frames for %.1f s' % (name, ecu, span))
        frames += rows
    levels = csv_rows(os.path.join(d, 'motion', 'cal_levels.csv'), 'time_s,segment,inclination_deg')
    if len(levels) < 2 or {r[1] for r in levels} != {'2', '3'}:
        raise Incomplete('motion/cal_levels.csv: %d readings, segments %s' % (len(levels), sorted({r[1] for r in levels})))
    strikes = 0
    for name in ('cal', 'eval'):
        truth = csv_rows(os.path.join(d, 'impacts', name + '_truth.csv'),
                         'time_s,span,position,kind,path_m,q4_m,moving,strength_ms2')
        ref = csv_rows(os.path.join(d, 'impacts', name + '_ref.csv'), 'time_s,span,position')
        n = sum(1 for r in truth if r[3] == 'impact')
        if n == 0 or n != len(ref):
            raise Incomplete('impacts/%s: %d strikes in the truth, %d noted' % (name, n, len(ref)))
        rows, serials, t0, t1 = recording(os.path.join(d, 'impacts', name + '.tsv'))
        last = max(float(r[0]) for r in truth)
        if len(serials) != 6 or t1 < last:
            raise Incomplete('impacts/%s.tsv ends before its last strike' % name)
        frames += rows
        strikes += n
    return frames, strikes


def main():
    ap = argparse.ArgumentParser(description='Checks that a dataset folder in crane-dev\'s layout is complete.')
    ap.add_argument('dir', metavar='DIR')
    d = ap.parse_args().dir
    try:
        frames, strikes = check(d)
    except (Incomplete, OSError, ValueError, IndexError) as e:
        print('incomplete %s: %s' % (d, e))
        return 1
    print('complete %s: %d frames, %d strikes' % (d, frames, strikes))
    return 0


if __name__ == '__main__':
    sys.exit(main())
