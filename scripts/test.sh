#!/usr/bin/env bash
# Builds and runs the whole test suite: optimised with warnings as errors
# (preset ci), then under AddressSanitizer + UndefinedBehaviorSanitizer
# (preset ci-debug), then the client's threaded tests under ThreadSanitizer
# (preset tsan), then the fuzz preset (clang + libFuzzer): its ctest fuzzes
# every target of fuzz/ for BOOMSENSE_FUZZ_SECONDS (10 s) each. Installs
# missing dependencies first.
#
# It runs in a reduced environment (issue 21): PATH holds only the system's
# own folders, no user site-packages, nothing else inherited but HOME and the
# ccache folder, so it cannot lean on a tool or a Python module installed by
# hand: a green run here is a green run on a fresh machine. After each preset
# scripts/test_margins.py lists every test that used more than half of its
# timeout (the suite must pass on slower machines of this kind too).
set -euo pipefail
if [[ -z ${BOOMSENSE_REDUCED_ENV:-} ]]; then
  home=${HOME:-/root}
  exec env -i BOOMSENSE_REDUCED_ENV=1 PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME="$home" LANG=C.UTF-8 \
    TERM="${TERM:-dumb}" PYTHONNOUSERSITE=1 CCACHE_DIR="${CCACHE_DIR:-$home/.cache/ccache}" \
    BOOMSENSE_FUZZ_SECONDS="${BOOMSENSE_FUZZ_SECONDS:-10}" BOOMSENSE_TEST_PRESETS="${BOOMSENSE_TEST_PRESETS:-}" \
    bash "$0" "$@"
fi
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
jobs=$(nproc)
presets=${BOOMSENSE_TEST_PRESETS:-ci ci-debug tsan fuzz}
start=$(date +%s)
for preset in $presets; do
  echo "== $preset ($(($(date +%s) - start)) s) ==" >&2
  # The interpreter by name: a build folder configured before (under another
  # PATH) may hold another one in its cache.
  # tsan: the live page test's simulator is the ci preset's optimised one
  # when this run built it (test equipment; saves building it under TSan).
  sim=
  if [ "$preset" = tsan ] && [ -x build/ci/bin/boomsense ] && [[ " $presets " == *" ci "* ]]; then
    sim=$PWD/build/ci/bin/boomsense
  fi
  cmake --preset "$preset" -DBOOMSENSE_PYTHON3=/usr/bin/python3 -DBOOMSENSE_SIM_EXECUTABLE="$sim" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  ctest --preset "$preset" -j "$jobs" --output-junit junit.xml
  /usr/bin/python3 scripts/test_margins.py "build/$preset"
done
echo "== all presets passed in $(($(date +%s) - start)) s ==" >&2
