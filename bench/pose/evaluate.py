#!/usr/bin/env python3
"""Joint-angle errors of a replay against the simulator's truth (stdlib only).

usage: evaluate.py A.csv truth.csv labels.csv [--skip-s 5]

Prints RMSE / mean / max of q2 and q3 over the whole recording (after the
first --skip-s seconds, while the filters converge), and the max error over
the constant-rate slew sweeps (labels `slew-sweep-*`): the figures of
docs/performance.md.
"""
import bisect
import csv
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "test", "integration"))
from harness import take_option  # noqa: E402


def main():
    args = sys.argv[1:]
    skip_s = take_option(args, "--skip-s", 5.0, float)
    if len(args) != 3:
        sys.exit(__doc__)
    est = list(csv.DictReader(open(args[0])))
    truth = list(csv.DictReader(open(args[1])))
    labels = [(float(r["time_s"]), r["motion"]) for r in csv.DictReader(open(args[2]))]
    tt = [float(r["time_s"]) for r in truth]
    q2t = [float(r["q2_rad"]) for r in truth]
    q3t = [float(r["q3_rad"]) for r in truth]
    lt = [t for t, _ in labels]
    t0 = tt[0] + skip_s
    e2, e3, s2, s3 = [], [], [], []
    for r in est:
        t = float(r["time_s"])
        if t < t0 or t > tt[-1]:
            continue
        k = bisect.bisect_left(tt, t)
        if k == 0 or k >= len(tt):
            continue
        w = (t - tt[k - 1]) / (tt[k] - tt[k - 1])
        ref2 = math.degrees(q2t[k - 1] + w * (q2t[k] - q2t[k - 1]))
        ref3 = math.degrees(q3t[k - 1] + w * (q3t[k] - q3t[k - 1]))
        d2, d3 = float(r["q2_deg"]) - ref2, float(r["q3_deg"]) - ref3
        e2.append(d2)
        e3.append(d3)
        j = bisect.bisect_right(lt, t) - 1
        if j >= 0 and labels[j][1].startswith("slew-sweep"):
            s2.append(d2)
            s3.append(d3)

    def stats(e):
        if not e:
            return "n/a"
        rmse = math.sqrt(sum(x * x for x in e) / len(e))
        return "rmse %.3f mean %+.3f max %.3f" % (rmse, sum(e) / len(e), max(abs(x) for x in e))

    print("q2 lift:     %s deg (n=%d)" % (stats(e2), len(e2)))
    print("q3 transfer: %s deg" % stats(e3))
    print("constant-rate slew sweeps: q2 max %.3f, q3 max %.3f deg (n=%d)" % (
        max((abs(x) for x in s2), default=float("nan")), max((abs(x) for x in s3), default=float("nan")), len(s2)))


main()
