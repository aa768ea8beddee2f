#!/usr/bin/env bash
# GIVEN short simulated sessions of one crane
# WHEN the offline commands calibrate and replay them
# THEN angles and impacts come out in range, and bad input gets one-line errors.
set -euo pipefail
B=$1
config=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/boomsense-pipeline-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
expect_error() {  # expect_error PATTERN CMD...: non-zero exit, one line on stderr naming PATTERN
  local pattern=$1; shift
  if "$@" >"$work/out" 2>"$work/err"; then fail "expected an error from: $*"; fi
  grep -q -- "$pattern" "$work/err" || { cat "$work/err" >&2; fail "error does not name '$pattern': $*"; }
  [[ $(grep -c '^boomsense: error:' "$work/err") -eq 1 ]] || { cat "$work/err" >&2; fail "not exactly one error line"; }
}
crane=$config/crane.toml
cd "$config/.."

$B sim --programme random --seed 5 --duration 60 --out "$work/drive" >/dev/null 2>&1
$B sim --programme random --seed 6 --duration 60 --out "$work/eval" >/dev/null 2>&1
$B sim --programme impacts --seed 7 --out "$work/strikes" >/dev/null 2>&1
$B sim --programme calibration --seed 4 --out "$work/imu" >/dev/null 2>&1
mkdir -p "$work/calib"
# The units' temperature calibration: every seed drives another trajectory
# at other temperatures, so angles without it are degrees off.
$B calib imu --calib "$work/calib" "$work"/imu/calib_pose*.tsv >/dev/null 2>&1

# Joint angles: fit on one drive, replay another; replay prints the error
# statistics against the CAN reference.
$B calib pose --config "$crane" --calib "$work/calib" --can "$work/drive/can.log" "$work/drive/recording.tsv" >"$work/pose.txt" 2>/dev/null
[[ -f $work/calib/pose.json ]] || fail "calib pose wrote no pose.json"
$B replay --config "$crane" --calib "$work/calib" --can "$work/eval/can.log" --angles "$work/a.csv" \
  "$work/eval/recording.tsv" >"$work/replay.txt" 2>/dev/null
head -1 "$work/a.csv" | grep -qx 'time_s,q2_deg,q3_deg' || fail "A.csv header"
rows=$(($(wc -l <"$work/a.csv") - 1))
((rows > 5000)) || fail "A.csv has $rows rows for 60 s at 100 Hz"
# One-minute sessions: the angles within a degree (the benchmarks measure
# the real figures on longer, held-out ones).
awk '/^q2 lift|^q3 transfer/ { if ($4 + 0 > 1.0) bad = 1 } END { exit bad }' "$work/replay.txt" ||
  { cat "$work/replay.txt" >&2; fail "joint-angle RMSE above 1 deg"; }

# Impacts: fit on the strike session and replay it.
$B calib impacts --config "$crane" --calib "$work/calib" --can "$work/strikes/can.log" \
  --reference "$work/strikes/impacts_reference.csv" "$work/strikes/recording.tsv" >/dev/null 2>&1
$B replay --config "$crane" --calib "$work/calib" --can "$work/strikes/can.log" --impacts "$work/e.csv" \
  "$work/strikes/recording.tsv" >/dev/null 2>&1
head -1 "$work/e.csv" | grep -qx 'time_s,primary_unit,span,position,magnitude_ms2' || fail "E.csv header"
$B report --out "$work/report" --config "$crane" --can "$work/strikes/can.log" --impacts "$work/e.csv" \
  --impact-reference "$work/strikes/impacts_reference.csv" >"$work/report.txt" 2>/dev/null
pct=$(sed -n 's/^right span: .*(\([0-9.]*\) %).*/\1/p' "$work/report.txt")
[[ -n $pct ]] || { cat "$work/report.txt" >&2; fail "no right-span figure"; }
awk -v p="$pct" 'BEGIN { exit !(p >= 80) }' || fail "right span $pct % on the fitted session"

# Bad input.
grep -v "1193049" "$work/eval/recording.tsv" >"$work/no-unit4.tsv"
expect_error "unit 4" $B replay --config "$crane" --calib "$work/calib" --angles "$work/a2.csv" "$work/no-unit4.tsv"
grep -v "0CFF1080" "$work/drive/can.log" >"$work/noref.log"
expect_error "no reference message" $B calib pose --config "$crane" --calib "$work/calib" --can "$work/noref.log" "$work/drive/recording.tsv"
mkdir -p "$work/empty"
expect_error "pose.json" $B replay --config "$crane" --calib "$work/empty" --angles "$work/a3.csv" "$work/eval/recording.tsv"
expect_error "is an input" $B replay --config "$crane" --calib "$work/calib" --angles "$work/eval/recording.tsv" "$work/eval/recording.tsv"
printf 'time_s,span,position\n100.0,2,0.5\n' >"$work/far.csv"
expect_error "outside the recording" $B calib impacts --config "$crane" --calib "$work/calib" --reference "$work/far.csv" "$work/strikes/recording.tsv"
printf 'time_s,span,position\n100.0,9,0.5\n' >"$work/badspan.csv"
expect_error "badspan.csv:2" $B calib impacts --config "$crane" --calib "$work/calib" --reference "$work/badspan.csv" "$work/strikes/recording.tsv"
# Lines 2000-2099 written twice in place, and 100 old lines again at the end.
awk 'NR >= 2000 && NR < 2100 { print } { print }' "$work/eval/recording.tsv" >"$work/dup.tsv"
sed -n '3000,3099p' "$work/eval/recording.tsv" >>"$work/dup.tsv"
$B replay --config "$crane" --calib "$work/calib" --angles "$work/a4.csv" "$work/dup.tsv" >"$work/dup.txt" 2>/dev/null
grep -q ' 100 duplicates, 100 out of order' "$work/dup.txt" || { cat "$work/dup.txt" >&2; fail "duplicated / out-of-order lines not counted"; }
echo "offline pipeline: all checks passed"
