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
source "$(dirname "$0")/lib.sh"
$B sim --programme impacts --seed 4 --out "$work/strikes" >/dev/null
slice "$work/strikes" 1700000044.0 1700000051.0 "$out/strikes.tsv" "$out/strikes_can.log" \
  "boomsense sim --programme impacts --seed 4" test/golden/make_strikes.sh
echo "wrote $out/strikes.tsv ($(wc -l <"$out/strikes.tsv") lines), $out/strikes_can.log"
