#!/bin/sh
# BROAD attitude benchmark, from a clean clone:
#   bench/attitude/run_broad.sh [BROAD_DIR] [BUILD_DIR]
# Builds `boomsense` and `attitude_speed` (release preset) unless BUILD_DIR
# already holds them, creates the benchmark-only virtual environment
# build/venv-bench with vqf + numpy (never needed by the tests), and runs
# broad_bench.py: every trial through `boomsense attitude` (improved and
# paper variants), VQF 6D and a complementary filter, then the speed runs;
# then the same trials clipped per axis as an MPU-6050 at +-8 g / +-500 deg/s
# clips them (docs/attitude.md, "Saturation"). The result tables are written
# to build/attitude_broad.md and build/attitude_broad_clipped.md as well.
set -eu
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BROAD=${1:-$ROOT/../shared/broad}
BUILD=${2:-$ROOT/build/release}
VENV=$ROOT/build/venv-bench

if [ ! -x "$BUILD/bin/boomsense" ] || [ ! -x "$BUILD/bin/attitude_speed" ]; then
  cmake --preset release -S "$ROOT" -B "$BUILD"
  cmake --build "$BUILD" --target boomsense attitude_speed
fi
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import vqf, numpy" 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet vqf numpy
fi
"$VENV/bin/python" "$ROOT/bench/attitude/broad_bench.py" --bin "$BUILD/bin" --broad "$BROAD" \
  --markdown "$ROOT/build/attitude_broad.md"
exec "$VENV/bin/python" "$ROOT/bench/attitude/broad_bench.py" --bin "$BUILD/bin" --broad "$BROAD" \
  --clip-accel-g 8 --clip-gyro-dps 500 --markdown "$ROOT/build/attitude_broad_clipped.md"
