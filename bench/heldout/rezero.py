#!/usr/bin/env python3
"""A level check per session (`replay --levels`), scored as crane_eval.py scores.

    /usr/bin/python3 bench/heldout/rezero.py --data CRANE_DIR --cmd build/release/bin/boomsense
                                             --work W [--eval PATH/crane_eval.py]

Runs crane_eval.py --levels (the contract's commands, no ECU anywhere) with
--work W, then replays the evaluation drive once more with
`--levels CRANE_DIR/motion/eval_levels.csv` (the same level read at a rest
of that session: `boomsense sim`'s dataset.work_level_rests) into
W/angles_rezero.csv, and scores both A.csv files with crane_eval.py's own
score_angles. Prints one line:

    REZERO base_lift=.. base_transfer=.. base_slew=.. lift=.. transfer=.. slew=.. beta2_change=.. beta3_change=..
    RESULT ... (crane_eval.py's; lift_rmse, transfer_rmse, slew_max and the means the re-zeroed ones)

Refuses (exit 1) when the crane has no eval_levels.csv with both segments, or
when crane_eval.py did not print its RESULT (an incomplete input is not scored).
"""
import argparse
import csv
import importlib.util
import os
import re
import subprocess
import sys



def add_common_arguments(ap):
    """--data, --cmd, --work, --eval, --mode: what rezero.py and
    bench/crane_dev/rezero_from_truth.py both take."""
    ap.add_argument('--data', required=True)
    ap.add_argument('--cmd', required=True)
    ap.add_argument('--work', required=True)
    ap.add_argument('--eval', default=None)
    ap.add_argument('--mode', choices=('levels', 'ecu'), default='levels',
                    help='levels: crane_eval.py --levels; ecu: crane_eval.py with the ECU, then calib pose --can '
                         'with --levels (the readings kept beside the ECU calibration) before replay --levels')


def find_eval(given, prog):
    """crane_eval.py: --eval, or ../shared's, or /work/shared's; exits when none is there."""
    eval_py = given or next((p for p in ('../shared/crane-dev/crane_eval.py', '/work/shared/crane-dev/crane_eval.py')
                             if os.path.exists(p)), None)
    if not eval_py or not os.path.exists(eval_py):
        sys.exit('%s: error: no crane_eval.py (--eval)' % prog)
    return eval_py


def replay_levels(cmd, data, work, levels, angles, prog):
    """The evaluation drive replayed with --levels LEVELS into ANGLES, with
    WORK/calib; returns replay's `re-zeroed from ...` line and the two changes
    it printed (deg, as text). Exits naming what failed."""
    if os.path.exists(angles):
        os.remove(angles)
    rp = subprocess.run([cmd, 'replay', '--config', os.path.join(data, 'crane.toml'), '--calib',
                         os.path.join(work, 'calib'), '--angles', angles, '--levels', levels,
                         os.path.join(data, 'motion', 'eval.tsv')], capture_output=True, text=True)
    if rp.returncode != 0:
        sys.exit('%s: error: replay --levels failed: %s' % (prog, rp.stderr.strip()[-300:]))
    m = re.search(r're-zeroed from .*: lift ([-+0-9.]+) deg, lift \+ transfer ([-+0-9.]+) deg.*', rp.stdout)
    if not m:
        sys.exit('%s: error: replay --levels did not say what it re-zeroed: %s' % (prog, rp.stdout.strip()[-300:]))
    return m.group(0), m.group(1), m.group(2)


def calibrate(eval_py, data, cmd, work, mode, prog):
    """crane_eval.py into WORK (with --levels in levels mode; in ecu mode then
    calib pose --can --levels into WORK/calib, the level's readings kept beside
    the ECU calibration). Returns crane_eval.py as a module and its RESULT line;
    exits naming the step that failed."""
    os.makedirs(work, exist_ok=True)
    flag = ['--levels'] if mode == 'levels' else []
    out = subprocess.run([sys.executable, eval_py, '--data', data, '--cmd', cmd] + flag + ['--work', work],
                         capture_output=True, text=True)
    result = [l for l in out.stdout.splitlines() if l.startswith('RESULT ')]
    if out.returncode != 0 or not result:
        sys.exit('%s: error: crane_eval.py %s failed: %s' % (prog, ' '.join(flag), (out.stdout + out.stderr).strip()[-300:]))
    if mode == 'ecu':
        mot = os.path.join(data, 'motion')
        cp = subprocess.run([cmd, 'calib', 'pose', '--config', os.path.join(data, 'crane.toml'), '--calib',
                             os.path.join(work, 'calib'), '--can', os.path.join(mot, 'cal_can.log'), '--levels',
                             os.path.join(mot, 'cal_levels.csv'), os.path.join(mot, 'cal.tsv')],
                            capture_output=True, text=True)
        if cp.returncode != 0:
            sys.exit('%s: error: calib pose --can --levels failed: %s' % (prog, cp.stderr.strip()[-300:]))
    spec = importlib.util.spec_from_file_location('crane_eval', eval_py)
    ce = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ce)
    return ce, result[-1]


def main():
    ap = argparse.ArgumentParser()
    add_common_arguments(ap)
    a = ap.parse_args()
    eval_py = find_eval(a.eval, 'rezero.py')
    levels = os.path.join(a.data, 'motion', 'eval_levels.csv')
    if not os.path.exists(levels):
        sys.exit('rezero.py: error: %s: missing (a dataset of dataset.work_level_rests >= 1)' % levels)
    with open(levels) as f:
        segments = {int(r['segment']) for r in csv.DictReader(f)}
    if segments != {2, 3}:
        sys.exit('rezero.py: error: %s: segments %s, both 2 and 3 needed' % (levels, sorted(segments)))
    ce, result = calibrate(eval_py, a.data, a.cmd, a.work, a.mode, 'rezero.py')
    angles = os.path.join(a.work, 'angles_rezero.csv')
    _, beta2_change, beta3_change = replay_levels(a.cmd, a.data, a.work, levels, angles, 'rezero.py')

    def figures(path):
        A = ce.read_csv(path, ['time_s', 'q2_deg', 'q3_deg'], 'replay --angles')
        import numpy as np
        s = ce.score_angles(np.array(A), os.path.join(a.data, 'motion', 'eval_truth.csv'))
        return (s['lift']['rmse'], s['transfer']['rmse'], max(s['slew_lift']['max'], s['slew_transfer']['max']),
                s['lift']['mean'], s['transfer']['mean'])

    b = figures(os.path.join(a.work, 'angles.csv'))
    r = figures(angles)
    print('REZERO base_lift=%.3f base_transfer=%.3f base_slew=%.3f lift=%.3f transfer=%.3f slew=%.3f '
          'beta2_change=%s beta3_change=%s' % (b[:3] + r[:3] + (beta2_change, beta3_change)))
    # crane_eval.py's RESULT with the re-zeroed angles' figures in place of
    # its own (the impacts' are unchanged: replay --levels moves no impact),
    # for bench/heldout/run.sh's table (--modes levels-rezero).
    kv = [x.split('=', 1) for x in result.split()[1:]]
    mine = {'lift_rmse': r[0], 'transfer_rmse': r[1], 'slew_max': r[2], 'lift_mean': r[3], 'transfer_mean': r[4]}
    print('RESULT ' + ' '.join('%s=%s' % (k, ('%.3f' % mine[k]) if k in mine else v) for k, v in kv))


if __name__ == '__main__':
    main()
