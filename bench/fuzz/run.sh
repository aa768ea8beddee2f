#!/usr/bin/env bash
# Fuzzing benchmark (docs/fuzzing.md, docs/performance.md): runs every
# libFuzzer target of the fuzz preset until RUNS executions (default
# 1 000 000) on a fresh copy of its committed corpus, and prints per target
# the executions, executions per second and crashes. Refuses to report
# (exit 1) a target that stopped short of RUNS or crashed; its crash input
# is kept in the work directory.
#   bench/fuzz/run.sh [BUILD_DIR (default build/fuzz)] [RUNS] [MAX_LEN]
# MAX_LEN (bytes per input): default libFuzzer's, the larger of 4096 and the
# largest seed (a seed cut short would hide the keys at its end).
# TARGETS="fuzz_datagram fuzz_recording" runs a subset. Build first: cmake --preset fuzz && cmake --build --preset fuzz -j2
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/fuzz}
runs=${2:-1000000}
max_len_option=()
[[ -n ${3:-} ]] && max_len_option=(-max_len="$3")
work=$(mktemp -d "${TMPDIR:-/tmp}/boomsense-fuzz-bench.XXXXXX")
targets=${TARGETS:-$(cd fuzz/corpus && ls)}  # TARGETS="fuzz_a fuzz_b": a subset
printf '%-22s %12s %10s %8s\n' target executions exec/s crashes
failed=0
for t in $targets; do
  bin=$build/fuzz/$t
  [[ -x $bin ]] || { echo "fuzz bench: $bin not built" >&2; exit 1; }
  mkdir -p "$work/$t/corpus"
  cp -r "fuzz/corpus/$t/." "$work/$t/corpus/"
  status=0
  "$bin" -runs="$runs" "${max_len_option[@]}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$work/$t/" "$work/$t/corpus" >"$work/$t/log" 2>&1 || status=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/$t/log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/$t/log" | tail -1)
  crashes=$(find "$work/$t" -maxdepth 1 -name 'crash-*' -o -maxdepth 1 -name 'leak-*' -o -maxdepth 1 -name 'timeout-*' |
    wc -l)
  ((status != 0 && crashes == 0)) && crashes=1
  printf '%-22s %12s %10s %8s\n' "$t" "${execs:-?}" "${rate:-?}" "$crashes"
  if ((status != 0 || crashes != 0)) || [[ -z $execs ]] || ((execs < runs)); then
    echo "fuzz bench: $t did not reach $runs executions without a crash (log and inputs: $work/$t)" >&2
    failed=1
  fi
done
if ((failed)); then exit 1; fi
rm -rf "$work"
