#!/usr/bin/env bash
# Joint-angle benchmark (issue 7) on simulator recordings.
#
#   bench/pose/run.sh [--bindir build/release/bin] [--work DIR] [--cal-seed N] [--eval-seeds "A B"]
#
# One crane (the simulator's hardware seed of config/sim.toml: the same six
# units in every session, as in the field): a temperature-sweep calibration
# session -> calib imu; a motion drive (seed --cal-seed) with its CAN log ->
# calib pose; then other motion recordings (other seeds: other noise, timing,
# temperatures) replayed and scored against the simulator's truth. Both our
# pipeline (improved filter, slew compensation, robust fit) and the design
# document's (paper filter, no compensation, eq. 5-6 means) are run.
set -euo pipefail
source "$(dirname "$0")/../lib.sh"
work=build/bench-pose
cal_seed=21
eval_seeds="22 23 24"
bench_options cal-seed=cal_seed eval-seeds=eval_seeds -- "$@"
calsession=$(sim calibration 20)
drive=$(sim motion "$cal_seed")
declare -A flags=([ours]="" [design-document]="--attitude paper --no-slew-compensation")
declare -A fit=([ours]="robust" [design-document]="design-document")
declare -A imu=([ours]="auto" [design-document]="design-document")
for variant in ours design-document; do
  c=$work/calib-$variant
  rm -rf "$c" && mkdir -p "$c"
  $B calib imu --method "${imu[$variant]}" --calib "$c" "$calsession"/calib_pose*.tsv >/dev/null 2>&1
  # shellcheck disable=SC2086
  $B calib pose ${flags[$variant]} --method "${fit[$variant]}" --config $crane --calib "$c" --can "$drive/can.log" \
    "$drive/recording.tsv" 2>/dev/null | sed "s/^/[$variant] /"
  for seed in $eval_seeds; do
    ev=$(sim motion "$seed")
    # shellcheck disable=SC2086
    $B replay ${flags[$variant]} --config $crane --calib "$c" --can "$ev/can.log" --angles "$work/a-$variant-$seed.csv" \
      "$ev/recording.tsv" >/dev/null 2>&1
    echo "== $variant: calibrated on drive seed $cal_seed, scored on motion seed $seed"
    python3 bench/pose/evaluate.py "$work/a-$variant-$seed.csv" "$ev/truth.csv" "$ev/labels.csv"
  done
done
