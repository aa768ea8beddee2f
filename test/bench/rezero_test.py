"""bench/heldout/rezero.py against stand-ins for crane_eval.py and boomsense:
it refuses a crane without both segments' readings of its evaluation drive,
scores crane_eval.py's A.csv and the re-zeroed one with crane_eval.py's own
score_angles, and puts the re-zeroed figures into the RESULT it passes on."""

import os
import subprocess
import sys

from bench_test_support import check, temporary_root

script = sys.argv[1]

# crane_eval.py's stand-in: its --levels run writes W/angles.csv (lift 0.5
# deg off) and W/calib, prints a RESULT; read_csv/score_angles as the real
# one's names, scoring the RMSE of A.csv's columns against 10 / -40 deg.
FAKE_EVAL = r'''
import os, sys
import numpy as np
def read_csv(path, header, name):
    return np.loadtxt(path, delimiter=',', skiprows=1, ndmin=2)
def score_angles(A, truth_path):
    e2, e3 = A[:, 1] - 10.0, A[:, 2] + 40.0
    st = lambda e: dict(rmse=float(np.sqrt(np.mean(e * e))), mean=float(np.mean(e)), max=float(np.max(np.abs(e))))
    return dict(lift=st(e2), transfer=st(e3), slew_lift=st(e2[:2]), slew_transfer=st(e3[:2]))
if __name__ == '__main__':
    work = sys.argv[sys.argv.index('--work') + 1]
    os.makedirs(os.path.join(work, 'calib'), exist_ok=True)
    with open(os.path.join(work, 'angles.csv'), 'w') as f:
        f.write('time_s,q2_deg,q3_deg\n' + ''.join('%d,10.5,-40\n' % t for t in range(5)))
    print('RESULT lift_rmse=0.500 lift_mean=0.500 transfer_rmse=0.000 slew_max=0.500 span_acc_all=0.900')
'''
# boomsense's stand-in: `replay ... --angles A ...` writes the angles right.
FAKE_CMD = r'''#!/bin/sh
while [ $# -gt 0 ]; do [ "$1" = --angles ] && out=$2; shift; done
printf 'time_s,q2_deg,q3_deg\n0,10.01,-40\n1,10.01,-40\n2,9.99,-40\n' > "$out"
echo "replay: re-zeroed from x (1 segment-2 and 1 segment-3 readings): lift -0.490 deg, lift + transfer -0.490 deg against the calibration"
'''

with temporary_root('rezero_test_') as root:
    ev = os.path.join(root, 'crane_eval.py')
    open(ev, 'w').write(FAKE_EVAL)
    cmd = os.path.join(root, 'boomsense')
    open(cmd, 'w').write(FAKE_CMD)
    os.chmod(cmd, 0o755)
    data = os.path.join(root, 'crane')
    os.makedirs(os.path.join(data, 'motion'))
    run = lambda: subprocess.run([sys.executable, script, '--data', data, '--cmd', cmd, '--work',
                                  os.path.join(root, 'w'), '--eval', ev], capture_output=True, text=True)
    # GIVEN no eval_levels.csv THEN refused, naming it
    r = run()
    check(r.returncode != 0 and 'eval_levels.csv: missing' in r.stderr, 'no readings not refused: ' + r.stderr)
    # GIVEN segment 2 only THEN refused
    levels = os.path.join(data, 'motion', 'eval_levels.csv')
    open(levels, 'w').write('time_s,segment,inclination_deg\n1,2,10\n')
    r = run()
    check(r.returncode != 0 and 'both 2 and 3 needed' in r.stderr, 'one segment not refused: ' + r.stderr)
    # GIVEN both THEN the base and the re-zeroed figures, and RESULT carries the latter
    open(levels, 'w').write('time_s,segment,inclination_deg\n1,2,10\n1,3,60\n')
    r = run()
    check(r.returncode == 0, 'rezero.py failed: ' + r.stderr)
    rez = [l for l in r.stdout.splitlines() if l.startswith('REZERO ')]
    check(len(rez) == 1 and 'base_lift=0.500' in rez[0] and ' lift=0.010 ' in rez[0] and 'beta2_change=-0.490' in rez[0],
          'REZERO line: ' + r.stdout)
    res = [l for l in r.stdout.splitlines() if l.startswith('RESULT ')]
    check(len(res) == 1 and 'lift_rmse=0.010' in res[0] and 'span_acc_all=0.900' in res[0] and
          'lift_mean=0.003' in res[0], 'RESULT line: ' + r.stdout)
print('ok: rezero.py refuses incomplete readings and passes the re-zeroed figures on')
