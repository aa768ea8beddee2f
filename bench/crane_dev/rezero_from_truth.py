#!/usr/bin/env python3
"""`replay --levels` on a crane folder that has no level reading of its
evaluation drive (crane-dev): the readings made up from its truth.

    /usr/bin/python3 bench/crane_dev/rezero_from_truth.py --data build/crane-dev --cmd build/release/bin/boomsense
                                                          --work W [--rests 1,3] [--eval PATH/crane_eval.py]

What a level would read at an evaluation rest is assumed to be the true
segment angle (q2 on segment 2, q2 + q3 + 90 deg on segment 3) plus the mean
of the calibration readings' level-minus-truth for that segment (the boom
bends under the level; the mean is the best guess at another pose, and the
spread of those differences is how far the guess may be off), without the
level's noise. Rests: 2 s or more with every joint below 0.02 deg/s in the
truth; N readings spread over them as `boomsense sim` spreads its own
(index (k N_rests + N_rests / 2) / N), each 1.2 s into its rest.

Runs crane_eval.py --levels --work W (the contract's commands), then for each
N: writes W/eval_levels_N.csv, replays the evaluation drive with --levels into
W/angles_rezero_N.csv, and scores it with crane_eval.py's score_angles. Prints
`REZERO_TRUTH rests=N lift=.. transfer=.. slew=.. lift_mean=.. transfer_mean=..`
per N after `REZERO_TRUTH rests=0 ...` (crane_eval.py's own A.csv). Refuses
a folder without cal_levels.csv, cal_truth.csv and eval_truth.csv.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'heldout'))
import rezero  # noqa: E402  (bench/heldout/rezero.py: the contract's commands and the ECU's calib pose --levels)


def rests_of(truth, min_s=2.0, still_degps=0.02):
    t = truth[:, 0]
    rate = np.abs(np.gradient(np.degrees(truth[:, 1:4]), t, axis=0)).max(axis=1)
    still = rate < still_degps
    out, i = [], 0
    while i < len(still):
        if not still[i]:
            i += 1
            continue
        j = i
        while j < len(still) and still[j]:
            j += 1
        if t[j - 1] - t[i] >= min_s:
            out.append((t[i], t[j - 1]))
        i = j
    return out


def segment_angle(truth, t, segment):
    i = min(np.searchsorted(truth[:, 0], t), len(truth) - 1)
    q2, q3 = np.degrees(truth[i, 2]), np.degrees(truth[i, 3])
    return q2 if segment == 2 else q2 + q3 + 90.0


def main():
    ap = argparse.ArgumentParser()
    rezero.add_common_arguments(ap)
    ap.add_argument('--rests', default='1,3')
    a = ap.parse_args()
    eval_py = rezero.find_eval(a.eval, 'rezero_from_truth.py')
    motion = os.path.join(a.data, 'motion')
    for f in ('cal_levels.csv', 'cal_truth.csv', 'eval_truth.csv', 'eval.tsv'):
        if not os.path.exists(os.path.join(motion, f)):
            sys.exit('rezero_from_truth.py: error: %s: missing' % os.path.join(motion, f))
    counts = [int(x) for x in a.rests.split(',')]
    if any(n < 1 for n in counts):
        sys.exit('rezero_from_truth.py: error: --rests takes counts of 1 or more')
    cal_truth = np.loadtxt(os.path.join(motion, 'cal_truth.csv'), delimiter=',', skiprows=1)
    eval_truth = np.loadtxt(os.path.join(motion, 'eval_truth.csv'), delimiter=',', skiprows=1)
    cal_levels = np.loadtxt(os.path.join(motion, 'cal_levels.csv'), delimiter=',', skiprows=1, ndmin=2)
    offset = {}
    for seg in (2, 3):
        d = [v - segment_angle(cal_truth, t, seg) for t, s, v in cal_levels if int(s) == seg]
        if not d:
            sys.exit('rezero_from_truth.py: error: cal_levels.csv has no segment %d reading' % seg)
        offset[seg] = float(np.mean(d))
        print('segment %d: calibration level - truth %s deg, mean %+.3f' % (seg, ' '.join('%+.3f' % x for x in d),
                                                                           offset[seg]))
    rests = rests_of(eval_truth)
    if len(rests) < max(counts):
        sys.exit('rezero_from_truth.py: error: %d rests in the evaluation drive, %d asked' % (len(rests), max(counts)))

    ce, _ = rezero.calibrate(eval_py, a.data, a.cmd, a.work, a.mode, 'rezero_from_truth.py')

    def report(n, path):
        A = np.array(ce.read_csv(path, ['time_s', 'q2_deg', 'q3_deg'], 'replay --angles'))
        s = ce.score_angles(A, os.path.join(motion, 'eval_truth.csv'))
        print('REZERO_TRUTH rests=%d lift=%.3f transfer=%.3f slew=%.3f lift_mean=%+.3f transfer_mean=%+.3f' % (
            n, s['lift']['rmse'], s['transfer']['rmse'], max(s['slew_lift']['max'], s['slew_transfer']['max']),
            s['lift']['mean'], s['transfer']['mean']))

    report(0, os.path.join(a.work, 'angles.csv'))
    for n in counts:
        levels = os.path.join(a.work, 'eval_levels_%d.csv' % n)
        with open(levels, 'w') as f:
            f.write('time_s,segment,inclination_deg\n')
            for k in range(n):
                t0, t1 = rests[(k * len(rests) + len(rests) // 2) // n]
                t = min(t1 - 0.3, t0 + 1.2)
                for seg in (2, 3):
                    f.write('%.3f,%d,%.3f\n' % (t, seg, segment_angle(eval_truth, t, seg) + offset[seg]))
        angles = os.path.join(a.work, 'angles_rezero_%d.csv' % n)
        print(rezero.replay_levels(a.cmd, a.data, a.work, levels, angles, 'rezero_from_truth.py')[0])
        report(n, angles)


if __name__ == '__main__':
    main()
