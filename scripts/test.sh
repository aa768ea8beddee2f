#!/usr/bin/env bash
# Builds and runs the whole test suite twice: optimised with warnings as
# errors (preset ci), then under AddressSanitizer + UndefinedBehaviorSanitizer
# (preset ci-debug), then the client's threaded tests under ThreadSanitizer
# (preset tsan), then the fuzz preset (clang + libFuzzer): its ctest fuzzes
# every target of fuzz/ for BOOMSENSE_FUZZ_SECONDS (10 s) each. Installs
# missing dependencies first.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
jobs=$(nproc)
for preset in ci ci-debug; do
  echo "== $preset ==" >&2
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  ctest --preset "$preset" -j "$jobs"
done
# ThreadSanitizer on the client's threads (page server, terminal view): only
# the targets its tests need (tsan_targets), only those tests.
echo "== tsan ==" >&2
cmake --preset tsan >/dev/null
cmake --build --preset tsan -j "$jobs"
ctest --preset tsan -j "$jobs"
echo "== fuzz ==" >&2
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$jobs"
ctest --preset fuzz -j "$jobs"
