#!/usr/bin/env bash
# Held-out benchmark (issues 12, 22, 23): K simulated cranes that no
# development run has seen, in crane-dev's layout, scored by crane-dev's own
# crane_eval.py, both ways: with the ECU's CAN log (`calib pose --can`) and
# without any ECU (`calib pose --levels`, crane_eval.py --levels).
#
#   bench/heldout/run.sh [--cranes K] [--first N] [--bindir build/release/bin] [--work DIR]
#                        [--crane-dev DIR] [--eval PATH/crane_eval.py] [--dev] [--classic]
#                        [--modes ecu,levels[,levels-rezero,ecu-rezero]]
#
# Cranes (docs/performance.md, "held-out"): `boomsense sim --programme
# dataset --config config/sim-fleet.toml` (the fleet: MPU-6050s with the
# datasheet's cross-axis errors, clamps off the drawing, fast slews, hurried
# calibration drives). Held-out crane k (k = 0 .. K-1) is
#     --hardware-seed $((3000000 + N + k)) --seed $((4000000 + N + k))
# (N = --first, default 0): its units, mounting, boom, hydraulics, wave paths
# and ECU come from the hardware seed, its drives, strike sessions,
# temperatures and power-ons from the seed. Seeds from 1 000 000 up are for
# scoring only: never tune against them, never use them in a test.
# --dev uses development cranes instead (hardware seed 300 + N + k, seed
# 400 + N + k): for trying changes, whose figures are not held out.
# --classic: config/sim.toml and the first held-out set (hardware seeds
# 1 000 000 + k, seeds 2 000 000 + k) of issue 12, for comparison with the
# figures of that time (its cranes come without hurried drives since issue 22).
#
# Each crane is generated into DIR/crane-H.partial and renamed to
# DIR/crane-H when `boomsense sim` succeeded; check_dataset.py then checks it
# is complete (every file, rows over the truth's duration, headers) before
# crane_eval.py runs on it. Prints one table: per crane and mode, and the
# mean of the RESULT figures per mode (crane-dev's rows too with
# --crane-dev), with each crane's own facts from session_facts.py beside
# them: the ECU's own transfer error at the evaluation drive's rests (what
# the ECU flow inherits from its reference) and the largest change of a
# joint unit's temperature between the two drives (the mean row: of its
# size). Modes: ecu (crane_eval.py), levels (crane_eval.py --levels),
# levels-rezero (rezero.py: the levels flow, then the evaluation drive
# replayed with `--levels motion/eval_levels.csv`, which config/sim-fleet.toml's
# cranes have; its RESULT carries the re-zeroed angles' figures), ecu-rezero
# (the same after the ECU flow, calib pose --can --levels). Exit 1 if a
# crane is incomplete or an evaluation fails.
set -euo pipefail
cd "$(dirname "$0")/../.."
cranes=3
first=0
bin=build/release/bin
work=build/heldout
crane_dev=
eval_py=../shared/crane-dev/crane_eval.py
hw_base=3000000
seed_base=4000000
label=held-out
sim_config=config/sim-fleet.toml
modes=ecu,levels
[[ -f $eval_py ]] || eval_py=/work/shared/crane-dev/crane_eval.py
while (($#)); do
  case "$1" in
    --cranes) cranes=$2; shift 2 ;;
    --first) first=$2; shift 2 ;;
    --bindir) bin=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --crane-dev) crane_dev=$2; shift 2 ;;
    --eval) eval_py=$2; shift 2 ;;
    --dev) hw_base=300; seed_base=400; label=development; shift ;;
    --classic) hw_base=1000000; seed_base=2000000; sim_config=config/sim.toml; shift ;;
    --modes) modes=$2; shift 2 ;;
    *) echo "run.sh: error: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[[ $cranes =~ ^[0-9]+$ && $first =~ ^[0-9]+$ ]] || { echo "run.sh: error: --cranes and --first take numbers" >&2; exit 2; }
B=$bin/boomsense
[[ -x $B ]] || { echo "run.sh: error: $B is not built (cmake --build --preset release --target boomsense)" >&2; exit 2; }
[[ -f $eval_py ]] || { echo "run.sh: error: no crane_eval.py at $eval_py (--eval)" >&2; exit 2; }
mkdir -p "$work"
# A copy of the binary for the whole run: a rebuild meanwhile would swap it
# under a running bench (a crane's commands then fail with "Permission
# denied" while the linker writes it, or mix two builds in one table).
cp "$B" "$work/boomsense.run" || { echo "run.sh: error: cannot copy $B into $work" >&2; exit 2; }
B=$work/boomsense.run
here=bench/heldout
status=0
declare -a names results

evaluate() {  # evaluate NAME DIR: crane_eval.py's RESULT line per mode into results[]; reports in DIR.MODE.eval.txt
  local name=$1 dir=$2 mode flag out facts
  # The crane's own facts (session_facts.py): the ECU's error at the
  # evaluation drive's rests and the units' temperature change between the
  # drives, appended to each mode's RESULT.
  # A side figure: when it cannot be had the crane is still scored.
  if ! facts=$(/usr/bin/python3 $here/session_facts.py "$dir"); then
    echo "run.sh: $name: warning: no session facts (above); the columns say nan" >&2
    facts="FACTS ecu_lift_mean=nan ecu_lift_rmse=nan ecu_transfer_mean=nan ecu_transfer_rmse=nan ecu_rests=0"
    facts+=" temp_change_u3=nan temp_change_u4=nan temp_change_u5=nan"
  fi
  for mode in ${modes//,/ }; do
    out=$work/$(basename "$2").$mode.eval.txt
    case $mode in
      ecu) cmd=(/usr/bin/python3 "$eval_py" --data "$dir" --cmd "$B") ;;
      levels) cmd=(/usr/bin/python3 "$eval_py" --data "$dir" --cmd "$B" --levels) ;;
      # The levels flow, then `replay --levels motion/eval_levels.csv` (a
      # level check per session; docs/pose.md): rezero.py.
      levels-rezero) cmd=(/usr/bin/python3 $here/rezero.py --data "$dir" --cmd "$B" --eval "$eval_py"
                          --work "$work/$(basename "$2").rezero") ;;
      # The ECU flow with the level's calibration readings kept beside it
      # (calib pose --can --levels), then the same replay --levels.
      ecu-rezero) cmd=(/usr/bin/python3 $here/rezero.py --data "$dir" --cmd "$B" --eval "$eval_py" --mode ecu
                       --work "$work/$(basename "$2").ecu-rezero") ;;
      *) echo "run.sh: error: unknown mode '$mode' (ecu, levels, levels-rezero, ecu-rezero)" >&2; exit 2 ;;
    esac
    if "${cmd[@]}" >"$out" 2>&1 && grep -q '^RESULT ' "$out"; then
      names+=("$name, $mode")
      results+=("$(grep '^RESULT ' "$out" | tail -1) ${facts#FACTS }")
    else
      echo "run.sh: $name ($mode): evaluation failed: $(tail -1 "$out")" >&2
      status=1
    fi
  done
}

for ((k = 0; k < cranes; k++)); do
  hw=$((hw_base + first + k))
  seed=$((seed_base + first + k))
  dir=$work/crane-$hw-$(basename "$sim_config" .toml)
  if [[ ! -d $dir ]] || ! /usr/bin/python3 $here/check_dataset.py "$dir" >/dev/null; then
    rm -rf "$dir" "$dir.partial"
    echo "run.sh: generating $label crane $hw (seed $seed) into $dir" >&2
    if ! $B sim --config "$sim_config" --programme dataset --hardware-seed "$hw" --seed "$seed" --out "$dir.partial" \
      2>"$work/crane-$hw.sim.txt"; then
      echo "run.sh: crane $hw: boomsense sim failed: $(tail -1 "$work/crane-$hw.sim.txt")" >&2
      status=1
      continue
    fi
    mv "$dir.partial" "$dir"
  fi
  if ! /usr/bin/python3 $here/check_dataset.py "$dir" >&2; then
    status=1
    continue
  fi
  evaluate "$label crane $hw (seed $seed)" "$dir"
done
if [[ -n $crane_dev ]]; then
  evaluate "crane-dev" "$crane_dev"
fi

# The table: per crane, then the mean over the held-out cranes.
/usr/bin/python3 - "${#names[@]}" ${names[@]+"${names[@]}"} ${results[@]+"${results[@]}"} <<'EOF'
import sys
n = int(sys.argv[1])
names, lines = sys.argv[2:2 + n], sys.argv[2 + n:2 + 2 * n]
cols = [('lift_rmse', 'lift RMSE'), ('transfer_rmse', 'transfer RMSE'), ('slew_max', 'max in slews'),
        ('span_acc_all', 'right span, all'), ('detected', 'detected'), ('n_ref', 'strikes'),
        ('mae_span', 'MAE span'), ('fp', 'false, strike rec.'), ('fp_motion', 'false, eval drive'),
        ('transfer_mean', 'transfer mean'), ('ecu_transfer_mean', "ECU's own transfer error"),
        ('temp_change', 'largest unit temperature change, degC')]
rows = []
for name, line in zip(names, lines):
    kv = dict(x.split('=', 1) for x in line.split()[1:])
    kv['temp_change'] = max((float(kv['temp_change_u%d' % k]) for k in (3, 4, 5)), key=abs)
    rows.append((name, {k: float(kv[k]) for k, _ in cols}))
print('| crane | ' + ' | '.join(h for _, h in cols) + ' |')
print('|---' * (len(cols) + 1) + '|')
fmt = lambda k, v: ('%d' % v) if k in ('detected', 'n_ref', 'fp', 'fp_motion') else \
    ('%+.1f' % v) if k == 'temp_change' else ('%.3f' % v)
for name, r in rows:
    print('| %s | ' % name + ' | '.join(fmt(k, r[k]) for k, _ in cols) + ' |')
for mode in sorted({name.rsplit(', ', 1)[1] for name, _ in rows}):
    held = [r for name, r in rows if not name.startswith('crane-dev') and name.endswith(', ' + mode)]
    if not held:
        continue
    kind = rows[0][0].split()[0]
    mean = {k: sum(abs(r[k]) if k == 'temp_change' else r[k] for r in held) / len(held) for k, _ in cols}
    print('| mean of %d %s, %s | ' % (len(held), kind, mode) +
          ' | '.join('%.1f' % mean[k] if k in ('detected', 'n_ref', 'fp', 'fp_motion') else
                     '%.1f (size)' % mean[k] if k == 'temp_change' else '%.3f' % mean[k]
                     for k, _ in cols) + ' |')
EOF
exit $status
