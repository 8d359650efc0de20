#!/usr/bin/env bash
# Runs a scenario as the simulated deployment (compose.yaml): builds the image if needed, brings the team up on
# its internal network, waits for the run's end, leaves the run in OUT (summary.json, trajectory.csv, report.html,
# and logs/ with every container's output), and brings the deployment down. Exit codes as `coop run`'s: 0
# converged, 1 task failed, 2 bad input, 3 a participant failed or the run did not end in time.
#   deploy/compose/run.sh [--devices none|simulated] SCENARIO OUT
# --devices simulated (default: the scenario's simulation.devices): each robot's coop-actuator and coop-mocap in
# their own containers, through the simulated hardware the sim hosts behind TCP ports (compose.devices.yaml);
# the device report (devices.json) goes to OUT/devices/.
# Root (podman) or a docker user. COOP_COMPOSE picks the tool ("podman-compose" default, or "docker compose"),
# COOP_DEB the package (default: build/coop_*_<arch>.deb, built with `cmake --build build --target package`).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
usage="usage: run.sh [--devices none|simulated] SCENARIO OUT"
devices=
if [ "${1:-}" = --devices ]; then
  devices=${2:?$usage}
  shift 2
  case "$devices" in none|simulated) ;; *) echo "run.sh: --devices $devices: expected none or simulated" >&2; exit 2 ;; esac
fi
scenario=${1:?$usage}
out=${2:?$usage}
compose=${COOP_COMPOSE:-podman-compose}
engine=${compose%% *}; [ "$engine" = podman-compose ] && engine=podman
say() { printf '[compose %s] %s\n' "$(date +%T)" "$*" >&2; }

[ -f "$scenario" ] || { echo "run.sh: no scenario file $scenario" >&2; exit 2; }
scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
scheme=$(awk '/^scheme:/ {print $2; exit}' "$scenario")
[ -n "$devices" ] || devices=$(awk '/^simulation:/ {s=1; next} s && /^[a-z]/ {s=0} s && /^ +devices:/ {print $2; exit}' "$scenario")
devices=${devices:-none}
ids=$(awk '/^agents:/ {a=1; next} a && /^[a-z]/ {a=0} a && /^ *- id:/ {print $3}' "$scenario" | tr '\n' ' ')
case "$scheme" in
  dnmpc|cnmpc) ;;
  *) echo "run.sh: $scenario: scheme '$scheme' is neither dnmpc nor cnmpc" >&2; exit 2 ;;
esac
if [ "$scheme" = dnmpc ] || [ "$devices" = simulated ]; then  # a service per robot
  [ "$ids" = "1 2 " ] || { echo "run.sh: $scenario: the compose files have robots 1 and 2; this scenario's are: $ids" >&2; exit 2; }
fi
mkdir -p "$out"
out=$(cd "$out" && pwd)

# the image: the base from debootstrap, then the package (rebuilt when the package changed)
deb=${COOP_DEB:-$(ls "$src"/build/coop_*_"$(dpkg --print-architecture)".deb 2> /dev/null | head -1 || true)}
if [ -z "$deb" ]; then
  say "no package: cmake --build $src/build --target package"
  cmake --build "$src/build" --target package > /dev/null
  deb=$(ls "$src"/build/coop_*_"$(dpkg --print-architecture)".deb | head -1)
fi
COOP_ENGINE=$engine "$here/make-base-image.sh" localhost/coop-debian12 >&2
sum=$(sha256sum "$deb" | cut -c1-16)
if [ "$($engine image inspect localhost/coop:latest --format '{{index .Config.Labels "coop.deb"}}' 2> /dev/null || true)" != "$sum" ]; then
  say "image localhost/coop:latest from $(basename "$deb")"
  context=$(mktemp -d /tmp/coop-image-XXXXXX)
  cp "$here/Containerfile" "$deb" "$context/"
  $engine build --pull=never --label coop.deb="$sum" -t localhost/coop:latest -f "$context/Containerfile" "$context" > "$out/image.log" 2>&1 \
    || { tail -20 "$out/image.log"; rm -rf "$context"; exit 3; }
  rm -rf "$context"
fi

project=${COOP_PROJECT:-coop$$}
runs=$(mktemp -d /tmp/coop-compose-runs-XXXXXX)
export COOP_SCENARIO_FILE=$scenario COOP_RUNS_DIR=$runs
cd "$here"
files=(-f compose.yaml -f "compose.$scheme.yaml")
if [ "$devices" = simulated ]; then  # the devices' files, written by the image's coop (no network)
  export COOP_DEVICES_DIR=$out/devices
  mkdir -p "$COOP_DEVICES_DIR"
  $engine run --rm --network none -v "$scenario:/mission.yaml:ro" -v "$COOP_DEVICES_DIR:/devices" localhost/coop:latest \
    coop simulated-devices --scenario /mission.yaml --dir /devices --host sim >&2 || exit 2
  files+=(-f compose.devices.yaml)
fi
down() {  # the containers and the network (podman-compose 1.0.3 leaves the network)
  $compose -p "$project" "${files[@]}" down -t 2 > /dev/null 2>&1 || true
  $engine network rm -f "${project}_team" > /dev/null 2>&1 || true
}
trap 'down; rm -rf "$runs"' EXIT
t0=$SECONDS
# shellcheck disable=SC2086
$compose -p "$project" "${files[@]}" up -d > "$out/up.log" 2>&1 || { cat "$out/up.log" >&2; exit 3; }
say "up: $project ($scheme, devices $devices) in $((SECONDS - t0)) s"
recorder=$($engine ps -a --filter "label=com.docker.compose.project=$project" --filter "label=com.docker.compose.service=recorder" --format '{{.Names}}' | head -1)
[ -n "$recorder" ] || { echo "run.sh: no recorder container in $project" >&2; exit 3; }
rc=$(timeout 600 $engine wait "$recorder" || echo 3)
say "the run ended (the recorder exited $rc) $((SECONDS - t0)) s after up"
mkdir -p "$out/logs"
for c in $($engine ps -a --filter "label=com.docker.compose.project=$project" --format '{{.Names}}'); do
  $engine logs "$c" > "$out/logs/$c.log" 2>&1 || true
done
run=$(ls -d "$runs"/*/ 2> /dev/null | head -1 || true)
if [ -n "$run" ]; then cp -r "$run". "$out/"; fi
exit "$rc"
