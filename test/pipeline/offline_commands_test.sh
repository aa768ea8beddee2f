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
# No ECU (issue 23): a small data set of the simulator with a digital
# level's readings at its calibration drive's rests; calib pose --levels,
# replay without any CAN log.
cat >"$work/small.toml" <<EOF
version = 1
crane_config = "$config/crane.toml"
[dataset]
pose_s = 12
cal_drive_s = 70
eval_drive_s = 30
level_rests = [5, 5]
[impacts]
series = 1
strikes_per_span = 1
baits_per_series = 1
[can]
# An ECU that stamps each reading 30 ms (+ 10 ms of filter) after the
# joints were there (for the latency check below).
processing_delay_s = [0.03, 0.03]
filter_time_constant_s = [0.01, 0.01]
EOF
$B sim --config "$work/small.toml" --programme dataset --seed 11 --hardware-seed 12 --out "$work/ds" >/dev/null 2>&1 ||
  fail "sim dataset"
ds=$work/ds
$B calib imu --calib "$work/lc" "$ds"/calib/pose_*.tsv >/dev/null 2>&1 || fail "calib imu on the data set"
# With the ECU: its lag is found on the right side (its reading stamped
# t + L describes t; before the tenth stop calib pose tried 0..20 ms of the
# wrong sign and chose 0).
mkdir "$work/lc_ecu" && cp "$work"/lc/imu-*.json "$work/lc_ecu/" || fail "copy the IMU calibrations"
$B calib pose --config "$ds/crane.toml" --calib "$work/lc_ecu" --can "$ds/motion/cal_can.log" "$ds/motion/cal.tsv" \
  >"$work/ecu.txt" 2>&1 || { cat "$work/ecu.txt" >&2; fail "calib pose --can on the data set"; }
grep -Eq 'ECU latency (30|40) ms' "$work/ecu.txt" || { grep latency "$work/ecu.txt" >&2; fail "the ECU's 40 ms lag not found"; }
$B calib pose --config "$ds/crane.toml" --calib "$work/lc" --levels "$ds/motion/cal_levels.csv" "$ds/motion/cal.tsv" \
  >"$work/levels.txt" 2>"$work/levels.err" || { cat "$work/levels.err" >&2; fail "calib pose --levels"; }
grep -q 'no ECU: [0-9]* level readings used' "$work/levels.txt" || { cat "$work/levels.txt" >&2; fail "levels report"; }
# This drive rests at one reach with the readings against gravity: the
# chassis' lean cannot be told from the column's axis, and that is said.
grep -q 'warning: the drive lacks: rests at one reach' "$work/levels.err" "$work/levels.txt" ||
  { cat "$work/levels.err" >&2; fail "no warning of the lean that one reach leaves unseen"; }
grep -q '"envelope"' "$work/lc/pose.json" || fail "pose.json without its envelope"
$B replay --config "$ds/crane.toml" --calib "$work/lc" --angles "$work/la.csv" "$ds/motion/eval.tsv" >/dev/null 2>&1 ||
  fail "replay after --levels"
# The angles against the simulator's truth, within a degree RMS (the
# benchmark measures the real figures).
awk -F, 'NR == FNR { if (FNR > 1) { t[FNR] = $1; q2[FNR] = $3 * 57.29578; q3[FNR] = $4 * 57.29578; n = FNR } next }
         FNR > 1 { while (i < n && t[i + 1] <= $1) i++; if (i > 1) { e2 += ($2 - q2[i]) ^ 2; e3 += ($3 - q3[i]) ^ 2; m++ } }
         END { r2 = sqrt(e2 / m); r3 = sqrt(e3 / m); printf "levels: lift %.3f transfer %.3f deg RMS (%d)\n", r2, r3, m;
               exit !(m > 2000 && r2 < 1.0 && r3 < 1.0) }' "$ds/motion/eval_truth.csv" "$work/la.csv" ||
  fail "the angles after calib pose --levels are more than a degree off"
# replay --levels (a level check per session) on the calibration drive with
# its own readings: the session the offsets came from, so the re-zero is
# small; a calibration against the ECU alone is refused, and nothing is written.
$B replay --config "$ds/crane.toml" --calib "$work/lc" --angles "$work/lz.csv" --levels "$ds/motion/cal_levels.csv" \
  "$ds/motion/cal.tsv" >"$work/rezero.txt" 2>&1 || { cat "$work/rezero.txt" >&2; fail "replay --levels"; }
sed -n 's/.*re-zeroed from .*: lift \([-+0-9.]*\) deg, lift + transfer \([-+0-9.]*\) deg.*/\1 \2/p' "$work/rezero.txt" |
  awk '{ exit !(NF == 2 && $1 * $1 < 0.01 && $2 * $2 < 0.01) }' ||
  { cat "$work/rezero.txt" >&2; fail "replay --levels on the calibration's own session re-zeroed by 0.1 deg or more"; }
[[ -s $work/lz.csv ]] || fail "replay --levels wrote no A.csv"
if $B replay --config "$ds/crane.toml" --calib "$work/lc_ecu" --angles "$work/le.csv" \
  --levels "$ds/motion/cal_levels.csv" "$ds/motion/cal.tsv" >"$work/rezero_ecu.txt" 2>&1; then
  fail "replay --levels accepted a calibration without a level reference"
fi
grep -q 'pose.json: holds no level reference' "$work/rezero_ecu.txt" || { cat "$work/rezero_ecu.txt" >&2; fail "the refusal's reason"; }
[[ ! -e $work/le.csv ]] || fail "a refused replay --levels left an A.csv"
# --no-gyro-fit with a level: the gyros stay as calibrated (their one fit
# here is the refinement by gravity, which it leaves out too).
grep -q 'gyro: gravity between rests' "$work/levels.txt" || fail "calib pose --levels did not refine the gyros by gravity"
mkdir "$work/lc_plain" && cp "$work"/lc/imu-*.json "$work/lc_plain/" || fail "copy the IMU calibrations"
$B calib pose --config "$ds/crane.toml" --calib "$work/lc_plain" --levels "$ds/motion/cal_levels.csv" --no-gyro-fit \
  "$ds/motion/cal.tsv" >"$work/levels_plain.txt" 2>&1 || { cat "$work/levels_plain.txt" >&2; fail "calib pose --levels --no-gyro-fit"; }
! grep -q 'gravity between rests' "$work/levels_plain.txt" || fail "--levels --no-gyro-fit still refined the gyros"
grep -q '"beta2_deg"' "$work/lc_plain/pose.json" || fail "--levels --no-gyro-fit wrote no pose.json"
# Readings too thin for a calibration are refused with the reason.
head -2 "$ds/motion/cal_levels.csv" >"$work/one.csv"
expect_error "too thin" $B calib pose --config "$ds/crane.toml" --calib "$work/lc" --levels "$work/one.csv" "$ds/motion/cal.tsv"
awk -F, 'NR == 1 || $2 == 2' "$ds/motion/cal_levels.csv" >"$work/seg2.csv"
expect_error "segment 3" $B calib pose --config "$ds/crane.toml" --calib "$work/lc" --levels "$work/seg2.csv" "$ds/motion/cal.tsv"
awk -F, 'NR == 1 { print; next } { printf "%.3f,%s,%s\n", $1 + 300, $2, $3 }' "$ds/motion/cal_levels.csv" >"$work/late.csv"
expect_error "not at a rest" $B calib pose --config "$ds/crane.toml" --calib "$work/lc" --levels "$work/late.csv" "$ds/motion/cal.tsv"
# --can with --levels: the ECU the reference, the readings kept for later
# checks; replay --levels then re-zeroes an ECU calibration too, and on the
# drive it came from by little.
mkdir "$work/lc_both" && cp "$work"/lc/imu-*.json "$work/lc_both/" || fail "copy the IMU calibrations"
$B calib pose --config "$ds/crane.toml" --calib "$work/lc_both" --can "$ds/motion/cal_can.log" \
  --levels "$ds/motion/cal_levels.csv" "$ds/motion/cal.tsv" >"$work/both.txt" 2>&1 ||
  { cat "$work/both.txt" >&2; fail "calib pose --can --levels"; }
grep -q "calib pose: the level's readings kept for later checks (replay --levels): against" "$work/both.txt" ||
  { cat "$work/both.txt" >&2; fail "calib pose --can --levels did not say how it keeps the readings"; }
grep -q '"offset_deg"' "$work/lc_both/pose.json" || fail "pose.json of --can --levels without the level's offsets"
$B replay --config "$ds/crane.toml" --calib "$work/lc_both" --angles "$work/lb.csv" --levels "$ds/motion/cal_levels.csv" \
  "$ds/motion/cal.tsv" >"$work/rezero_both.txt" 2>&1 || { cat "$work/rezero_both.txt" >&2; fail "replay --levels (ECU)"; }
sed -n 's/.*re-zeroed from .*: lift \([-+0-9.]*\) deg, lift + transfer \([-+0-9.]*\) deg.*/\1 \2/p' "$work/rezero_both.txt" |
  awk '{ exit !(NF == 2 && $1 * $1 < 1e-4 && $2 * $2 < 1e-4) }' ||
  { cat "$work/rezero_both.txt" >&2; fail "replay --levels of the ECU calibration's own drive did not re-zero by 0"; }
echo "offline pipeline: all checks passed"
