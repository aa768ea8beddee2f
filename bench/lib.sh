# Sourced by the bench/*/run.sh scripts (which set -euo pipefail): works from
# the repository root; $bin, $work and $B from the options, simulator
# sessions kept between runs.
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=build/release/bin
crane=config/crane.toml

# bench_options NAME=VAR... -- "$@": --bindir DIR sets $bin, --work DIR $work
# and each --NAME VALUE the script's VAR; any other option exits 2. Then
# B=$bin/boomsense and $work exists.
bench_options() {
  local -A var=([--bindir]=bin [--work]=work)
  while [[ $1 != -- ]]; do var[--${1%%=*}]=${1#*=}; shift; done
  shift
  while (($#)); do
    [[ -n $1 && -n ${var[$1]:-} ]] || { echo "run.sh: error: unknown option '$1'" >&2; exit 2; }
    printf -v "${var[$1]}" %s "$2"
    shift 2
  done
  B=$bin/boomsense
  mkdir -p "$work"
}

# sim PROGRAMME SEED: prints $work/PROGRAMME-SEED, simulated unless a run
# finished there (units.json is the session's last file).
sim() {
  local dir=$work/$1-$2
  [[ -f $dir/units.json ]] || $B sim --programme "$1" --seed "$2" --out "$dir" >/dev/null
  echo "$dir"
}
