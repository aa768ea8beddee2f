#!/usr/bin/env python3
"""bench/crane_dev/session_bias.py on a hand-made crane folder.

Units 3, 4 and 5 rest for 6 s in each of the four sessions with calib imu's
identity calibration. Unit 5 reads gravity 0, +8, -4 and +4 LSB high in
them (0, +19.2, -9.6, +9.6 mm/s^2), units 3 and 4 exactly g. The table must
give each session's |a| - g and the session-to-session spread; a missing
calibration file is refused with one line naming it.
"""

import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_test_support import check, temporary_root  # noqa: E402

SCRIPT = sys.argv[1]
SERIALS = {3: 1003, 4: 1004, 5: 1005}
SESSIONS = ['motion/cal.tsv', 'motion/eval.tsv', 'impacts/cal.tsv', 'impacts/eval.tsv']
UNIT5_LSB = [0, 8, -4, 4]


def write_folder(d):
    for sub in ('motion', 'impacts', 'calib'):
        os.makedirs(os.path.join(d, sub), exist_ok=True)
    with open(os.path.join(d, 'crane.toml'), 'w') as f:
        f.write('[units]\n' + ''.join('%d = %d\n' % (k, s) for k, s in SERIALS.items()))
    for s in SERIALS.values():
        with open(os.path.join(d, 'calib', 'imu-%d.json' % s), 'w') as f:
            json.dump({'knots': [{'temp_degC': 25.0, 'accel_bias_mps2': [0, 0, 0], 'accel_gain': [1, 1, 1],
                                  'gyro_bias_radps': [0, 0, 0]}], 'accel_cross': [0, 0, 0], 'gravity_mps2': 9.81}, f)
    for n, path in enumerate(SESSIONS):
        with open(os.path.join(d, path), 'w') as f:
            for i in range(1200):  # 6 s at 200 Hz
                t_us = 1000_000_000 + i * 5000
                for k, s in SERIALS.items():
                    az = 4096 + (UNIT5_LSB[n] if k == 5 else 0)
                    f.write('0\t0\t%d\t0\t0\t0\t-2000\t%d\t%d\t%d\t%d\t%d\t%d\n'
                            % (az, s, t_us // 10**6, t_us % 10**6, t_us // 10**6, t_us % 10**6, i))


def main():
    with temporary_root('session_bias_test.') as root:
        d = os.path.join(root, 'crane')
        write_folder(d)
        p = subprocess.run([sys.executable, SCRIPT, '--data', d, '--calib', os.path.join(d, 'calib')],
                           capture_output=True, text=True, timeout=60)
        check(p.returncode == 0, 'a complete folder: exit %d, %s' % (p.returncode, p.stderr.strip()))
        rows = {int(l.split()[0]): l for l in p.stdout.splitlines() if l[:1].isdigit()}
        check(sorted(rows) == [3, 4, 5], 'one row per unit, got %r' % p.stdout)
        for unit, lsb in ((3, [0] * 4), (4, [0] * 4), (5, UNIT5_LSB)):
            cells = rows[unit].split()
            means = [float(c) for c in cells if c.startswith(('+', '-'))]
            want = [x * 9.81 / 4096 * 1000 for x in lsb]
            check(len(means) == 4 and all(abs(m - w) < 0.06 for m, w in zip(means, want)),
                  'unit %d: |a| - g %r, expected %r' % (unit, means, [round(w, 1) for w in want]))
            check(rows[unit].count('n=1 ') == 4, 'unit %d: one rest per session: %r' % (unit, rows[unit]))
        # Unit 5's four means spread by 10.7 mm/s^2; RMS with units 3 and 4's 0.
        check('spread of the mean (RMS over units): 6.2 mm/s^2' in p.stdout, 'spread line: %r' % p.stdout)

        os.remove(os.path.join(d, 'calib', 'imu-1004.json'))
        p = subprocess.run([sys.executable, SCRIPT, '--data', d, '--calib', os.path.join(d, 'calib')],
                           capture_output=True, text=True, timeout=60)
        check(p.returncode == 1 and 'imu-1004.json' in p.stderr and p.stderr.count('\n') == 1,
              'a missing calibration file: exit %d, %r' % (p.returncode, p.stderr))
    print('session_bias.py: the table and the refusal as expected')


if __name__ == '__main__':
    main()
