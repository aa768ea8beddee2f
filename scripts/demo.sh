#!/usr/bin/env bash
# The main job on the simulated crane: `boomsense sim --live` (six IMU
# packages on pseudo-terminals, frames paced by the real clock, the ECU's CAN
# frames as a candump stream) -> one boomsense-server per package -> UDP on
# loopback -> boomsense-client running the estimator online with the live
# terminal view and the page on http://127.0.0.1:PORT/, recording to
# NAME_<local time>.tsv (default build/recordings/demo_<time>.tsv: under
# build/, so the checkout stays clean). Until Ctrl-C (or --duration-s).
#
#   sudo ./scripts/demo.sh [--duration-s S] [--http-port P] [--output NAME]
#                          [--seed N] [--programme motion|impacts|random|still]
#                          [--no-live] [--no-install] [--bindir DIR]
#                          [--mqtt [URL]] [--sparkplug [GROUP]] [--can-out FILE]
#                          [--no-ecu]
#
# Installs missing Debian packages first (needs root or sudo) and builds the
# programs with the release preset (--bindir: use programs built elsewhere,
# no install, no build). The first run fits the joint-angle and impact
# calibrations from a 90 s simulated drive and a strike session (`boomsense
# sim` + `boomsense calib pose|impacts`, under a minute) into
# build/demo-calib/ and reuses them. --programme impacts: the crane is struck
# every few seconds (impacts marked on the page). --no-live: the plain status
# line instead of the terminal view (the page still runs). --mqtt: publish
# pose, impacts and units (docs/mqtt.md) to URL; without a URL a local
# mosquitto is started on port 1883 when it is installed (watch it with
# `mosquitto_sub -t 'boomsense/#' -v`). --sparkplug: the MQTT channel in
# Sparkplug B (group GROUP, default demo; edge node demo; implies --mqtt,
# local broker unless --mqtt URL; docs/mqtt.md). --can-out FILE: the pose as
# J1939 frames in candump text, the proprietary message and the standard
# slope-sensor messages SSI2, ARI, ACCS of units 4, 3, 2 (docs/can-output.md).
# --no-ecu: a crane without joint sensors: the joint angles calibrated from a
# digital level's readings at the calibration drive's rests (calib pose
# --levels), the impacts without the ECU's extension, and no CAN at all while
# running (docs/pose.md).
set -euo pipefail
cd "$(dirname "$0")/.."

duration_s=0
http_port=8080
output=build/recordings/demo
seed=1
programme=motion
live=1
install=1
bin=
mqtt=
can_out=
ecu=1
sparkplug=
usage() { sed -n '2,34p' "$0" | sed 's/^# \{0,1\}//'; }
while (($#)); do
  case "$1" in
    --duration-s) duration_s=$2; shift 2 ;;
    --http-port) http_port=$2; shift 2 ;;
    --output) output=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --programme) programme=$2; shift 2 ;;
    --no-live) live=0; shift ;;
    --no-install) install=0; shift ;;
    --bindir) bin=$2; install=0; shift 2 ;;
    --mqtt) if [[ ${2:-} == mqtt://* || ${2:-} == mqtts://* ]]; then mqtt=$2; shift 2; else mqtt=local; shift; fi ;;
    --sparkplug) if [[ -n ${2:-} && ${2:-} != -* ]]; then sparkplug=$2; shift 2; else sparkplug=demo; shift; fi
                 [[ -n $mqtt ]] || mqtt=local ;;
    --can-out) can_out=$2; shift 2 ;;
    --no-ecu) ecu=0; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "demo.sh: error: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ $http_port =~ ^[0-9]+$ ]] || { echo "demo.sh: error: --http-port '$http_port' is not a port number" >&2; exit 2; }
[[ $seed =~ ^[0-9]+$ ]] || { echo "demo.sh: error: --seed '$seed' is not a number" >&2; exit 2; }

if ((install)); then ./scripts/install-deps.sh; fi
if [[ -z $bin ]]; then
  cmake --preset release >/dev/null
  cmake --build --preset release --target boomsense boomsense-server boomsense-client
  bin=build/release/bin
fi
config=config/crane.toml

# The calibrations of the simulated crane (its units are the same in every
# session: sim.toml's hardware_seed), fitted once as a user would: a still
# multi-pose temperature sweep -> calib imu; a motion drive with its CAN log
# -> calib pose; a row of strikes -> calib impacts (below).
calib=build/demo-calib/seed$seed
((ecu)) || calib=build/demo-calib/seed$seed-levels
if [[ ! -f $calib/pose.json ]]; then
  echo "demo: first run: fitting the IMU and joint-angle calibrations from simulated sessions into $calib (about a minute)" >&2
  drive=$(mktemp -d "${TMPDIR:-/tmp}/boomsense-drive.XXXXXX")
  mkdir -p "$calib"
  "$bin/boomsense" sim --programme calibration --seed "$seed" --out "$drive/cal" >/dev/null
  "$bin/boomsense" calib imu --calib "$calib" "$drive"/cal/calib_pose*.tsv >/dev/null
  rm -rf "$drive/cal"
  "$bin/boomsense" sim --seed "$seed" --out "$drive/run" >/dev/null
  if ((ecu)); then
    "$bin/boomsense" calib pose --config "$config" --calib "$calib" --can "$drive/run/can.log" \
      "$drive/run/recording.tsv" >&2
  else  # the digital level's readings the simulator wrote at the drive's rests
    "$bin/boomsense" calib pose --config "$config" --calib "$calib" --levels "$drive/run/levels.csv" \
      "$drive/run/recording.tsv" >&2
  fi
  rm -rf "$drive"
fi
if [[ ! -f $calib/impacts.json ]]; then
  drive=$(mktemp -d "${TMPDIR:-/tmp}/boomsense-strikes.XXXXXX")
  "$bin/boomsense" sim --programme impacts --seed "$seed" --out "$drive/run" >/dev/null
  can_arg=(--can "$drive/run/can.log")
  ((ecu)) || can_arg=()
  "$bin/boomsense" calib impacts --config "$config" --calib "$calib" --reference "$drive/run/impacts_reference.csv" \
    "${can_arg[@]}" "$drive/run/recording.tsv" >&2
  rm -rf "$drive"
fi

run=$(mktemp -d "${TMPDIR:-/tmp}/boomsense-demo.XXXXXX")
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$run"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Ports: the client's --count default, 50000, 50002, ...; the simulator's
# units are numbered by config/crane.toml, as the client numbers them.
base_port=50000
"$bin/boomsense" sim --live --programme "$programme" --seed "$seed" --pty-dir "$run/pty" --duration 0 >"$run/can.log" 2>"$run/sim.log" &
pids+=($!)
for i in 1 2 3 4 5 6; do
  for _ in $(seq 250); do [[ -e $run/pty/unit$i ]] && break; sleep 0.02; done
  [[ -e $run/pty/unit$i ]] || { echo "demo.sh: error: the simulator made no $run/pty/unit$i:" >&2; cat "$run/sim.log" >&2; exit 1; }
  "$bin/boomsense-server" 127.0.0.1 $((base_port + 2 * (i - 1))) "$run/pty/unit$i" 115200 2>>"$run/servers.log" &
  pids+=($!)
done
mkdir -p "$(dirname "$output")"
echo "demo: simulated crane, 6 units at 1 kHz; open http://127.0.0.1:$http_port/ (over SSH: ssh -L $http_port:127.0.0.1:$http_port HOST); Ctrl-C stops" >&2
view=(--live)
((live)) || view=()
egress=()
if [[ $mqtt == local ]]; then
  command -v mosquitto >/dev/null || { echo "demo.sh: error: --mqtt without a URL needs mosquitto (apt-get install mosquitto)" >&2; exit 1; }
  # A broker of the demo's own on loopback (a running system broker on 1883 serves as well).
  if ! (exec 3<>/dev/tcp/127.0.0.1/1883) 2>/dev/null; then
    printf 'listener 1883 127.0.0.1\nallow_anonymous true\n' >"$run/mosquitto.conf"
    mosquitto -c "$run/mosquitto.conf" 2>"$run/mosquitto.log" &
    pids+=($!)
    sleep 0.3
  fi
  mqtt=mqtt://127.0.0.1:1883
fi
if [[ -n $mqtt && -n $sparkplug ]]; then
  egress+=(--mqtt "$mqtt" --crane-id demo --sparkplug "$sparkplug")
  echo "demo: Sparkplug B to $mqtt, group $sparkplug, edge node demo (protobuf payloads): mosquitto_sub -t 'spBv1.0/#' -F '%t %l bytes'" >&2
elif [[ -n $mqtt ]]; then
  egress+=(--mqtt "$mqtt" --crane-id demo)
  echo "demo: MQTT to $mqtt: mosquitto_sub -t 'boomsense/demo/#' -v" >&2
fi
if [[ -n $can_out ]]; then
  # The proprietary pose message and the standard slope-sensor messages.
  cp "$config" "$run/crane.toml"
  printf '\n[can.output]\nmessages = ["proprietary", "standard"]\n' >>"$run/crane.toml"
  config=$run/crane.toml
  egress+=(--can-out-log "$can_out")
  echo "demo: CAN output to $can_out: 0CFF11B0 (pose), 0CF029B1..B3 (SSI2), 0CF02AB1..B3 (ARI), 0CF02DB1..B3 (ACCS)" >&2
fi
can_log=(--can-log "$run/can.log")
((ecu)) || can_log=()  # no ECU on the bus: the slew relative, the extension assumed (flagged so)
# The client exits by itself after --duration-s, or on Ctrl-C (SIGINT goes to
# the whole foreground process group) writing everything it received.
set +e
"$bin/boomsense-client" --count 6 --base-port "$base_port" --config "$config" --calib "$calib" \
  "${view[@]}" "${egress[@]}" --http "$http_port" "${can_log[@]}" --output "$output" --duration-s "$duration_s"
rc=$?
set -e
echo "demo: servers said:" >&2
grep -E "notice|warning|error" "$run/servers.log" | tail -n 12 >&2 || true
exit $rc
