#!/usr/bin/env bash
# How test/golden/recording.tsv, can.log and calib/ were made (run from the
# repository root with a release build; rewrites them: review the diff, then
# regenerate the expected outputs with BOOMSENSE_REGENERATE_GOLDEN=1, see
# golden_replay_test.cpp). The simulator's crane has the same six units in
# every session (session.hardware_seed), so calibrations of other sessions fit.
#
#   test/golden/make_recording.sh build/release/bin/boomsense
#
# The committed files were made by the simulator and calibration commands as
# of 30d0434 (build that commit to reproduce them byte for byte). The
# simulator has changed since (seed 22's drive now ends at 197.6 s, before
# this window): with today's build this script stops there (no row in the window), and
# a new golden needs a new window (and new reviewed outputs) chosen on
# today's session.
#
# The recording: 3.9 s of the motion programme (seed 22) around its
# "obstacle-perpendicular-hard" step: an abrupt 6 deg slew, a hard strike on
# the tool at 1700000199.766667 s (span 1, position 0), the slew back; all six
# units at 1 kHz, padding blanks removed (fields may carry them or not).
set -euo pipefail
source "$(dirname "$0")/lib.sh"
# The window first: nothing committed is rewritten if it is not in the session.
$B sim --programme motion --seed 22 --out "$work/eval" >/dev/null
slice "$work/eval" 1700000198.4 1700000202.3 "$out/recording.tsv" "$out/can.log" \
  "boomsense sim --programme motion --seed 22" test/golden/make_recording.sh
$B sim --programme calibration --seed 20 --out "$work/cal" >/dev/null
$B sim --programme motion --seed 21 --out "$work/drive" >/dev/null
$B sim --programme impacts --seed 3 --out "$work/strikes" >/dev/null
rm -rf "$out/calib" && mkdir -p "$out/calib"
$B calib imu --calib "$out/calib" "$work"/cal/calib_pose*.tsv >/dev/null
$B calib pose --config config/crane.toml --calib "$out/calib" --can "$work/drive/can.log" "$work/drive/recording.tsv" >/dev/null
$B calib impacts --config config/crane.toml --calib "$out/calib" --can "$work/strikes/can.log" \
  --reference "$work/strikes/impacts_reference.csv" "$work/strikes/recording.tsv" >/dev/null
# The imu-*.json files name their pose files: keep only the base names.
sed -i 's|"file": ".*/\(calib_pose[0-9]*\.tsv\)"|"file": "\1"|' "$out"/calib/imu-*.json
echo "wrote $out/recording.tsv ($(wc -l <"$out/recording.tsv") lines), $out/can.log, $out/calib/"
