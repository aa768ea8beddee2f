#!/usr/bin/env bash
# crane-dev through the contract commands, scored by crane-dev's own
# crane_eval.py, for both pipelines (issue 12, docs/performance.md):
#   ours             boomsense as it is;
#   design-document  the same commands with `--pipeline design-document`
#                    (design_document_cmd.sh): the design document's methods
#                    throughout (calib imu per-temperature fits with its 20 s
#                    smoothing, eqs. 5-6 means, the paper's filter without any
#                    motion compensation, the section 4.4.1 detector and the
#                    section 4.4.2 rules).
#
#   bench/crane_dev/run.sh [--bindir build/release/bin] [--work build/crane-dev-bench] [--data DIR]
#
# Prints crane_eval.py's report for each and a last table; exit 1 if either
# evaluation fails or crane-dev is incomplete.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=build/release/bin
work=build/crane-dev-bench
data=
shared=../shared/crane-dev
[[ -d $shared ]] || shared=/work/shared/crane-dev
while (($#)); do
  case "$1" in
    --bindir) bin=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    *) echo "run.sh: error: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[[ -x $bin/boomsense ]] || { echo "run.sh: error: $bin/boomsense is not built" >&2; exit 2; }
[[ -f $shared/crane_eval.py ]] || { echo "run.sh: error: no crane-dev at $shared" >&2; exit 2; }
mkdir -p "$work"
if [[ -z $data ]]; then
  data=$work/data
  "$shared/unpack.sh" "$data" >/dev/null
fi
B=$(cd "$bin" && pwd)/boomsense
declare -A result
for pipeline in ours design-document; do
  cmd=$B
  if [[ $pipeline == design-document ]]; then
    cmd=$work/design_document_cmd.sh
    printf '#!/usr/bin/env bash\nexec %q "$@" --pipeline design-document\n' "$B" >"$cmd"
    # crane_eval.py puts the options first and the recordings last; CLI11 takes
    # an option after the positionals, so appending is enough.
    chmod +x "$cmd"
  fi
  out=$work/$pipeline.txt
  if ! python3 "$shared/crane_eval.py" --data "$data" --cmd "$cmd" --work "$work/$pipeline" >"$out" 2>&1; then
    echo "run.sh: error: crane_eval.py failed for the $pipeline pipeline: $(tail -1 "$out")" >&2
    exit 1
  fi
  cat "$out"
  result[$pipeline]=$(grep '^RESULT ' "$out")
done
echo
printf '%-16s %9s %9s %9s %9s %9s %9s %7s %7s\n' pipeline lift_rmse trans_rmse slew_max right_all mae_span detected fp fp_drive
for pipeline in ours design-document; do
  r=${result[$pipeline]}
  get() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<"$r"; }
  printf '%-16s %9s %9s %9s %9s %9s %9s %7s %7s\n' "$pipeline" "$(get lift_rmse)" "$(get transfer_rmse)" \
    "$(get slew_max)" "$(get span_acc_all)" "$(get mae_span)" "$(get detected)/$(get n_ref)" "$(get fp)" "$(get fp_motion)"
done
