#!/bin/sh
# `boomsense report` as a process on hand-made files: HTML + SVG written, the
# numbers on stdout; one-line errors naming file and line, exit status 1, and
# an input is never overwritten.
set -u
BIN=$1
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# ECU reference at 100 Hz for 2 s: q2 = 0.1745 rad (1745 = 0x06D1), q4 = 2.5 m (0x09C4).
awk 'BEGIN { for (i = 0; i < 200; ++i) printf "(%.6f) can0 0CFF1080#0000D1060000C409\n", 1000 + i * 0.01 }' > "$DIR/can.log"
# Estimates 0.5 deg above the reference lift angle, 1 deg below on transfer.
awk 'BEGIN { print "time_s,q2_deg,q3_deg"; for (i = 0; i < 180; ++i) printf "%.3f,%.4f,%.4f\n", 1000.05 + i * 0.01, 0.1745 * 180 / 3.14159265358979 + 0.5, -1 }' > "$DIR/a.csv"
printf 'time_s,span,position\n1000.5,2,0.5\n1001.0,3,0.2\n1001.5,4,0.5\n' > "$DIR/ref.csv"
printf 'time_s,primary_unit,span,position,magnitude_ms2\n1000.51,2,2,0.6,40\n1001.01,3,2,0.9,40\n1001.2,1,1,0.1,40\n1001.8,1,1,0.0,90\n' > "$DIR/e.csv"
printf 'time_s,kind,span,position\n1000.5,boom-strike,2,0.5\n1001.0,boom-strike,3,0.2\n1001.5,boom-strike,4,0.5\n1001.79,marker,1,0\n' > "$DIR/truth.csv"
printf 'time_s,motion\n1000.0,still\n1001.0,lift-up\n' > "$DIR/labels.csv"

"$BIN" report --out "$DIR/r" --angles "$DIR/a.csv" --can "$DIR/can.log" --impacts "$DIR/e.csv" \
  --impact-reference "$DIR/ref.csv" --labels "$DIR/labels.csv" >"$DIR/out" 2>"$DIR/err" || fail "run: $(cat "$DIR/err")"
for f in index.html summary.txt q2_trajectory.svg q3_trajectory.svg angle_error.svg angle_error_box.svg \
         q2_error_by_label.svg impact_confusion.svg impact_location.svg impact_abs_error.svg; do
  [ -s "$DIR/r/$f" ] || fail "missing $f"
done
grep -q 'img src="impact_confusion.svg"' "$DIR/r/index.html" || fail "index.html does not embed the heat map"
grep -q "^q2 lift  *180 *0.500 *0.500" "$DIR/out" || fail "q2 error stats: $(cat "$DIR/out")"
grep -q "^q3 transfer  *180 *-1.000 *1.000" "$DIR/out" || fail "q3 error stats: $(cat "$DIR/out")"
grep -q "right span: 1 of 2 paired (50.0 %)" "$DIR/out" || fail "right span: $(cat "$DIR/out")"
grep -q "misses: 1 of 3 strikes" "$DIR/out" || fail "misses: $(cat "$DIR/out")"
grep -q "false detections: 2 " "$DIR/out" || fail "false detections without truth: $(cat "$DIR/out")"
grep -q "MAE 0.2000 spans" "$DIR/out" || fail "MAE (0.1 and 0.3 spans): $(cat "$DIR/out")"
cmp -s "$DIR/out" "$DIR/r/summary.txt" || fail "summary.txt differs from stdout"

# With the truth, the event at the marker ground contact is not false.
"$BIN" report --out "$DIR/r2" --impacts "$DIR/e.csv" --impact-reference "$DIR/ref.csv" \
  --impact-truth "$DIR/truth.csv" >"$DIR/out" 2>"$DIR/err" || fail "truth run: $(cat "$DIR/err")"
grep -q "false detections: 1 .*1 more events match true non-reference impacts" "$DIR/out" || fail "truth: $(cat "$DIR/out")"

# Bad inputs: one line on stderr naming file and line, status 1.
printf 'time_s,primary_unit,span,position\n1000.5,2,2,0.5\n' > "$DIR/nomag.csv"
"$BIN" report --out "$DIR/x" --impacts "$DIR/nomag.csv" --impact-reference "$DIR/ref.csv" 2>"$DIR/err"
[ $? -eq 1 ] || fail "missing column: status"
grep -q "^boomsense: error: .*nomag.csv:1: header lacks column 'magnitude_ms2'" "$DIR/err" || fail "missing column: $(cat "$DIR/err")"
[ "$(wc -l < "$DIR/err")" -eq 1 ] || fail "error is not one line"
printf 'time_s,span,position\n1000.5,2,0.5\n1001.0,7,0.2\n' > "$DIR/badspan.csv"
"$BIN" report --out "$DIR/x" --impacts "$DIR/e.csv" --impact-reference "$DIR/badspan.csv" 2>"$DIR/err"
[ $? -eq 1 ] || fail "bad span: status"
grep -q "badspan.csv:3: span '7' must be an integer 1..5" "$DIR/err" || fail "bad span: $(cat "$DIR/err")"
printf 'time_s,q2_deg,q3_deg\n5000.0,1,2\n5000.1,1,2\n' > "$DIR/late.csv"
"$BIN" report --out "$DIR/x" --angles "$DIR/late.csv" --can "$DIR/can.log" 2>"$DIR/err"
[ $? -eq 1 ] || fail "no overlap: status"
grep -q "late.csv: times 5000.000..5000.100 do not overlap .*can.log" "$DIR/err" || fail "no overlap: $(cat "$DIR/err")"
"$BIN" report --out "$DIR/x" --angles "$DIR/a.csv" 2>"$DIR/err"
[ $? -eq 1 ] || fail "angles without can: status"

# An input inside the output directory under an output's name is not overwritten.
mkdir -p "$DIR/o" && cp "$DIR/labels.csv" "$DIR/o/summary.txt"
"$BIN" report --out "$DIR/o" --angles "$DIR/a.csv" --can "$DIR/can.log" --labels "$DIR/o/summary.txt" >"$DIR/out" 2>"$DIR/err"
[ $? -eq 1 ] || fail "input as output: status"
grep -q "is an input of this command; refusing to overwrite it" "$DIR/err" || fail "input as output: $(cat "$DIR/err")"
cmp -s "$DIR/labels.csv" "$DIR/o/summary.txt" || fail "an input was changed"
[ ! -s "$DIR/out" ] && [ ! -e "$DIR/o/q2_trajectory.svg" ] || fail "wrote output before refusing"
echo "report_cli: ok"
