#!/usr/bin/env python3
"""bench/heldout/session_facts.py on a hand-made crane folder.

The folder's ECU reads q2 1 mrad high and q3 2 mrad low at the rests and
3 mrad off while the joints move and for 0.1 s after they stop (its filter;
neither must count); unit 4 runs 1.0 degC warmer in the evaluation drive
than in the calibration drive. Then the refusals: a missing file, an ECU log
without the reference frame, a crane with its own [can.reference] layout
(a [can.output] table is not one), a truth row that is not numbers.
"""

import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_test_support import check, temporary_root  # noqa: E402

SCRIPT = sys.argv[1]
SERIALS = {3: 1003, 4: 1004, 5: 1005}


def write_folder(d, can_section='', ecu_id='0CFF1080', head=''):
    os.makedirs(os.path.join(d, 'motion'), exist_ok=True)
    with open(os.path.join(d, 'crane.toml'), 'w') as f:
        f.write('# test crane\n' + head + '[units]\n' + ''.join('%d = %d\n' % (k, s) for k, s in SERIALS.items()))
        f.write(can_section)
    # Truth at 100 Hz: rest 0..4 s, q2 and q3 moving 4..6 s, rest 6..10 s.
    truth = []
    for i in range(1001):
        t = 1000.0 + i * 0.01
        s = min(max((t - 1004.0) / 2.0, 0.0), 1.0)
        truth.append((t, 0.1, 0.5 + 0.2 * s, -2.0 + 0.3 * s, 2.5))
    with open(os.path.join(d, 'motion/eval_truth.csv'), 'w') as f:
        f.write('time_s,q1,q2,q3,q4\n')
        for r in truth:
            f.write('%.6f,%.8f,%.8f,%.8f,%.6f\n' % r)
    with open(os.path.join(d, 'motion/eval_can.log'), 'w') as f:
        f.write('(1000.000100) can0 18EEFF80#0100204A008100A0\n')
        for i in range(0, 1000, 1):
            t, q1, q2, q3, q4 = truth[i]
            t += 0.005
            moving = 1004.0 < t < 1006.1  # the truth moves 1004..1006 s; the ECU lags it by 0.1 s
            e2, e3 = (0.003, 0.003) if moving else (0.001, -0.002)
            w = [round(q1 * 1e4), round((q2 + e2) * 1e4), round((q3 + e3) * 1e4)]
            data = ''.join((v & 0xFFFF).to_bytes(2, 'little').hex().upper() for v in w) + 'C409'
            f.write('(%.6f) can0 %s#%s\n' % (t, ecu_id, data))

    def recording(path, warmer_unit4):
        with open(path, 'w') as f:
            for i in range(200):
                for k, s in SERIALS.items():
                    raw = -2000 + (340 if (warmer_unit4 and k == 4) else 0)
                    f.write('0 0 4096 0 0 0 %d %d 1000 %d 1000 %d %d\n' % (raw, s, i * 1000, i * 1000 + 50, i))
    recording(os.path.join(d, 'motion/cal.tsv'), False)
    recording(os.path.join(d, 'motion/eval.tsv'), True)


def run(d):
    p = subprocess.run([sys.executable, SCRIPT, d], capture_output=True, text=True, timeout=30)
    return p.returncode, p.stdout, p.stderr


def main():
    with temporary_root('session_facts_test.') as root:
        good = os.path.join(root, 'good')
        write_folder(good)
        rc, out, err = run(good)
        check(rc == 0, 'a complete folder: exit %d, %s' % (rc, err.strip()))
        kv = dict(x.split('=', 1) for x in out.split()[1:])
        check(out.startswith('FACTS '), 'one FACTS line, got %r' % out)
        lift, transfer = float(kv['ecu_lift_mean']), float(kv['ecu_transfer_mean'])
        check(abs(lift - math.degrees(0.001)) < 0.004, 'ECU lift error at rests %.4f, expected %.4f deg'
              % (lift, math.degrees(0.001)))
        check(abs(transfer + math.degrees(0.002)) < 0.004, 'ECU transfer error at rests %.4f, expected %.4f deg'
              % (transfer, -math.degrees(0.002)))
        rests = int(kv['ecu_rests'])
        # 8 s of 10 at 100 Hz, less the 0.2 s after each stop and the 0.05 s
        # before each start (the ECU's filter still carries the motion).
        check(700 <= rests <= 780, '%d ECU frames at rests, expected about 770' % rests)
        check(abs(float(kv['temp_change_u4']) - 1.0) < 0.01, 'unit 4 temperature change %s, expected +1.0'
              % kv['temp_change_u4'])
        check(float(kv['temp_change_u3']) == 0.0 and float(kv['temp_change_u5']) == 0.0,
              'units 3 and 5 unchanged, got %s, %s' % (kv['temp_change_u3'], kv['temp_change_u5']))

        missing = os.path.join(root, 'missing')
        write_folder(missing)
        os.remove(os.path.join(missing, 'motion/eval_truth.csv'))
        rc, out, err = run(missing)
        check(rc == 1 and 'eval_truth.csv: missing' in err and err.count('\n') == 1,
              'a missing truth file: exit %d, %r' % (rc, err))

        other = os.path.join(root, 'other_id')
        write_folder(other, ecu_id='0CFF1081')
        rc, out, err = run(other)
        check(rc == 1 and 'eval_can.log: no frame with id 0CFF1080' in err,
              'an ECU log without the reference frame: exit %d, %r' % (rc, err))

        # docs/can.md's reference layout, in its three spellings, is refused;
        # the pose output's own table is not a reference layout.
        for n, (head, section) in enumerate((('', '[can.reference]\npgn = 0xFF11\n'),
                                             ('', '[can.reference.q2]\nstart_byte = 4\n'),
                                             ('can.reference.pgn = 0xFF11\n', ''))):
            layout = os.path.join(root, 'layout%d' % n)
            write_folder(layout, can_section=section, head=head)
            rc, out, err = run(layout)
            check(rc == 1 and 'crane.toml' in err and '[can.reference]' in err,
                  'a crane with its own reference layout (%r): exit %d, %r' % (head + section, rc, err))
            check(out == '', 'nothing on stdout when refused, got %r' % out)
        output = os.path.join(root, 'output')
        write_folder(output, can_section='[can.output]\npgn = 0xFF20\n')
        rc, out, err = run(output)
        check(rc == 0, 'a crane with a [can.output] table: exit %d, %r' % (rc, err))

        # A malformed truth row is named by file and line.
        bad = os.path.join(root, 'bad_truth')
        write_folder(bad)
        with open(os.path.join(bad, 'motion/eval_truth.csv'), 'a') as f:
            f.write('1010.0,0.1,x,-2.0,2.5\n')
        rc, out, err = run(bad)
        check(rc == 1 and 'eval_truth.csv:1003: a field that is not a number' in err,
              'a malformed truth row: exit %d, %r' % (rc, err))
    print('bench_session_facts: PASS')


if __name__ == '__main__':
    main()
