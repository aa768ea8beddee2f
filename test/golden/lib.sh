# Sourced by test/golden/make_*.sh BOOMSENSE (run from the repository root):
# $B is BOOMSENSE, $out this folder, $work a scratch folder removed at exit.
B=$1
out=test/golden
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# slice SESSION T0 T1 TSV CANLOG WHAT SCRIPT
# writes the rows of SESSION/recording.tsv received in [T0, T1) s (padding
# blanks removed) to TSV under one comment line naming WHAT and SCRIPT, and
# the lines of SESSION/can.log from T0 - 0.1 s to T1 to CANLOG.
slice() {
  local session=$1 t0=$2 t1=$3 tsv=$4 can=$5 what=$6 script=$7
  {
    echo "# $what, recv time $t0 .. $t1 s ($script)"
    awk -F'\t' -v a="$t0" -v b="$t1" '/^#/ { next } { t = $11 + $12 * 1e-6; if (t >= a && t < b) print }' \
      "$session/recording.tsv" | tr -d ' '
  } >"$work/slice.tsv"
  if ! grep -qv '^#' "$work/slice.tsv"; then
    echo "$script: no row of $session/recording.tsv was received in [$t0, $t1) s: the window is outside the session" >&2
    exit 1
  fi
  awk -v a="$t0" -v b="$t1" '{ t = substr($1, 2, 17) + 0; if (t >= a - 0.1 && t < b) print }' "$session/can.log" \
    >"$work/slice.log"
  mv "$work/slice.tsv" "$tsv"
  mv "$work/slice.log" "$can"
}
