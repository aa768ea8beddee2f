#!/usr/bin/env bash
# ctest's run of one libFuzzer target (fuzz preset): a fresh copy of its
# committed corpus in the build tree (the source tree is never written),
# fuzzed for a bounded time; any crash or failed property fails the test and
# leaves the input in WORKDIR as crash-*.
#   run_fuzzer.sh BINARY CORPUS_DIR WORKDIR SECONDS [libFuzzer options...]
set -euo pipefail
binary=$1 corpus=$2 work=$3 seconds=$4
shift 4
rm -rf "$work"
mkdir -p "$work/corpus"
cp -r "$corpus"/. "$work/corpus/"
exec "$binary" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$work/" "$@" "$work/corpus"
