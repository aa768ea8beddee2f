#!/usr/bin/env bash
# The simulator chain behind docs/report.md's figures: units calibrated on
# their calibration session, joint angles fitted on a motion drive, the impact
# locator fitted on strike session --cal-seed and scored on --eval-seed (other
# noise, jitter and network bursts), then `boomsense report` on the strike
# session and on the motion drive. Prints the report texts and the time each
# report took.
#
#   bench/report/run.sh [--bindir build/release/bin] [--work DIR] [--cal-seed 3] [--eval-seed 4] [--docs DIR]
#
# --docs DIR: also write the two reports into DIR/impacts and DIR/motion
# (docs/report/ holds the committed ones).
set -euo pipefail
source "$(dirname "$0")/../lib.sh"
work=build/bench-report
cal_seed=3
eval_seed=4
docs=
bench_options cal-seed=cal_seed eval-seed=eval_seed docs=docs -- "$@"
cal=$(sim impacts "$cal_seed")
ev=$(sim impacts "$eval_seed")
# The same seed gives the same units: IMU and pose calibration of the
# evaluation session's units come from their own calibration and motion runs.
units=$(sim calibration "$eval_seed")
drive=$(sim motion "$eval_seed")
calib=$work/calib-$cal_seed-$eval_seed
rm -rf "$calib" && mkdir -p "$calib"
$B calib imu --calib "$calib" "$units"/calib_pose0*.tsv >/dev/null
$B calib pose --config $crane --calib "$calib" --can "$drive/can.log" "$drive/recording.tsv" 2>/dev/null | tail -1
$B calib impacts --config $crane --calib "$calib" --can "$cal/can.log" \
  --reference "$cal/impacts_reference.csv" "$cal/recording.tsv" 2>/dev/null | tail -1
for run in impacts motion; do
  src=$ev; [[ $run == motion ]] && src=$drive
  $B replay --config $crane --calib "$calib" --can "$src/can.log" --angles "$work/a-$run.csv" \
    --impacts "$work/e-$run.csv" "$src/recording.tsv" >/dev/null 2>&1
  outs=("$work/report-$run")
  [[ -n $docs ]] && outs+=("$docs/$run")
  for out in "${outs[@]}"; do
    echo "== report: $run session seed $eval_seed (locator fitted on strike session seed $cal_seed) -> $out"
    start=$(date +%s.%N)
    $B report --out "$out" --config $crane --angles "$work/a-$run.csv" --can "$src/can.log" \
      --impacts "$work/e-$run.csv" --impact-reference "$src/impacts_reference.csv" \
      --impact-truth "$src/impacts_truth.csv" --labels "$src/labels.csv"
    echo "report took $(echo "$(date +%s.%N) - $start" | bc) s"
  done
done
