#!/usr/bin/env bash
# Replay speed (docs/performance.md, ## replay): CPU time (user + system) of
# `boomsense replay --angles --impacts` on one recording, best of N runs, and
# the real-time factor = the recording's span of receive times / CPU time.
#
#   bench/replay/bench_replay.sh BOOMSENSE CRANE.toml CALIB_DIR REC.tsv [RUNS]
#   e.g. bench/replay/bench_replay.sh build/release/bin/boomsense ../main/build/crane-dev/crane.toml \
#        /tmp/calib ../main/build/crane-dev/motion/eval.tsv 3
# CALIB_DIR needs pose.json and impacts.json (crane_eval.py --work DIR keeps them).
set -euo pipefail
B=$1 crane=$2 calib=$3 rec=$4 runs=${5:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
span=$(awk -F'\t' '!/^#/ { t = $11 + $12 * 1e-6; if (min == "" || t < min) min = t; if (t > max) max = t } END { printf "%.3f", max - min }' "$rec")
rows=$(grep -vc '^#' "$rec")
best=""
for i in $(seq "$runs"); do
  rm -f "$work/a.csv" "$work/e.csv"
  /usr/bin/time -f "%U %S" -o "$work/time" "$B" replay --config "$crane" --calib "$calib" \
    --angles "$work/a.csv" --impacts "$work/e.csv" "$rec" >/dev/null 2>&1
  cpu=$(awk '{ printf "%.3f", $1 + $2 }' "$work/time")
  echo "run $i: $cpu s CPU"
  if [[ -z $best ]] || awk -v a="$cpu" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$cpu; fi
done
awk -v s="$span" -v c="$best" -v n="$rows" 'BEGIN { printf "%d rows, %.1f s of recording, best %.3f s CPU: %.0fx real time, %.2f us per row\n", n, s, c, s / c, c / n * 1e6 }'
