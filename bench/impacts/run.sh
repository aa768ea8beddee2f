#!/usr/bin/env bash
# Impact detection and location benchmark (issue 8) on simulator recordings.
#
#   bench/impacts/run.sh [--bindir build/release/bin] [--work DIR] [--cal-seed N] [--eval-seeds "A B"]
#
# The locator is fitted on one strike session (strikes every 0.5 m, twice) and
# scored on strike sessions of other seeds (other noise, timing jitter,
# network bursts), never on the one it was fitted on. False detections are
# counted on motion recordings (the sim's motion programme: slews, joint
# moves, pendulum swings, dragging, tool-ground contacts) against every true
# impact the simulator logged (impacts_truth.csv, incl. tool markers and
# contacts), so a real contact is not a false detection.
# Prints the report summary of each run; docs/impacts.md quotes them.
set -euo pipefail
source "$(dirname "$0")/../lib.sh"
work=build/bench-impacts
cal_seed=3
eval_seeds="4 5 6"
motion_seeds="11 12"
bench_options cal-seed=cal_seed eval-seeds=eval_seeds motion-seeds=motion_seeds -- "$@"
# score METHOD SEED DIR TAG REPORT: DIR's session replayed with $work/calib
# into $work/TAG-METHOD-SEED.csv and reported in $work/REPORT-METHOD-SEED.
score() {
  local method=$1 seed=$2 dir=$3 tag=$4 report=$5
  $B replay --config $crane --calib "$work/calib" --can "$dir/can.log" --impacts "$work/$tag-$method-$seed.csv" \
    "$dir/recording.tsv" 2>/dev/null | grep impacts
  $B report --out "$work/$report-$method-$seed" --config $crane --can "$dir/can.log" \
    --impacts "$work/$tag-$method-$seed.csv" --impact-reference "$dir/impacts_reference.csv" \
    --impact-truth "$dir/impacts_truth.csv" 2>/dev/null
}
cal=$(sim impacts "$cal_seed")
rm -rf "$work/calib" && mkdir -p "$work/calib"
$B calib impacts --config $crane --calib "$work/calib" --can "$cal/can.log" \
  --reference "$cal/impacts_reference.csv" "$cal/recording.tsv" 2>/dev/null
for method in wave design-document; do
  sed -i "s/\"method\": \"[a-z-]*\"/\"method\": \"$method\"/" "$work/calib/impacts.json"
  for seed in $eval_seeds; do
    ev=$(sim impacts "$seed")
    echo "== $method: fitted on seed $cal_seed, scored on strike session seed $seed"
    score "$method" "$seed" "$ev" e report
  done
  for seed in $motion_seeds; do
    mo=$(sim motion "$seed")
    echo "== $method: false detections on motion recording seed $seed"
    score "$method" "$seed" "$mo" m motion
  done
done
sed -i 's/"method": "[a-z-]*"/"method": "wave"/' "$work/calib/impacts.json"
