#!/usr/bin/env bash
# How test/golden/strikes.tsv and strikes_can.log were made (run from the
# repository root; rewrites them: review the diff, then regenerate the
# expected outputs with BOOMSENSE_REGENERATE_GOLDEN=1, see
# golden_replay_test.cpp). The same crane as make_recording.sh's (the
# simulator's session.hardware_seed), so test/golden/calib fits it.
#
#   test/golden/make_strikes.sh build/ci/bin/boomsense
#
# The recording: 7.0 s of the impacts programme (seed 4) with three strikes
# (span 2 at 0.85, span 3 at 0.27 and 0.41, at 1700000045.79, 48.20 and
# 50.36 s in the simulator's truth) while the boom rests between them; all six
# units at 1 kHz, padding blanks removed.
set -euo pipefail
B=$1
out=test/golden
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
$B sim --programme impacts --seed 4 --out "$work/strikes" >/dev/null
t0=1700000044.0
t1=1700000051.0
{
  echo "# boomsense sim --programme impacts --seed 4, recv time $t0 .. $t1 s (test/golden/make_strikes.sh)"
  awk -F'\t' -v a=$t0 -v b=$t1 '/^#/ { next } { t = $11 + $12 * 1e-6; if (t >= a && t < b) print }' \
    "$work/strikes/recording.tsv" | tr -d ' '
} >"$out/strikes.tsv"
awk -v a=$t0 -v b=$t1 '{ t = substr($1, 2, 17) + 0; if (t >= a - 0.1 && t < b) print }' "$work/strikes/can.log" \
  >"$out/strikes_can.log"
echo "wrote $out/strikes.tsv ($(wc -l <"$out/strikes.tsv") lines), $out/strikes_can.log"
