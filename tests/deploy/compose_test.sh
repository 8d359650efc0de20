#!/usr/bin/env bash
# The compose deployment (deploy/compose/run.sh): the thesis' DNMPC (5.2.2) and CNMPC (5.2.1), each participant its
# own container on an internal network, run to convergence; then the lab's experiment (6.3.2) through simulated
# devices, each robot's coop-actuator and coop-mocap their own containers talking to the hardware the sim hosts
# over TCP, on the lock-step and on the real-time clock (no deadline miss); nothing of the deployment left behind.
#   compose_test.sh BUILD_DIR
# Needs root, podman, podman-compose and debootstrap (exit 77 without); uses BUILD_DIR's .deb (built if missing).
set -euo pipefail
build=$(cd "${1:?usage: compose_test.sh BUILD_DIR}" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
say() { printf '[compose-test %s] %s\n' "$(date +%T)" "$*"; }
fail() { say "FAILED: $*"; exit 1; }
if [ "$(id -u)" -ne 0 ] || ! command -v podman-compose > /dev/null || ! command -v debootstrap > /dev/null; then
  say "skipped: needs root, podman-compose and debootstrap (.ci/run installs them)"
  exit 77
fi
work=$(mktemp -d /tmp/coop-compose-test-XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$build/deploy-test"
printf '[containers]\ndefault_ulimits = []\n\n[engine]\nruntime = "runc"\n' > "$build/deploy-test/containers.conf"
export CONTAINERS_CONF=$build/deploy-test/containers.conf
deb=$(ls "$build"/coop_*_"$(dpkg --print-architecture)".deb 2> /dev/null | head -1 || true)
if [ -z "$deb" ]; then
  cmake --build "$build" --target package > "$work/package.log" 2>&1 || { tail -20 "$work/package.log"; fail "the package"; }
  deb=$(ls "$build"/coop_*_"$(dpkg --print-architecture)".deb | head -1)
fi
sed 's/^  clock: lockstep/  clock: realtime/' "$src/scenarios/thesis-6.3.2-experiment-dnmpc.yaml" > "$work/thesis-6.3.2-realtime.yaml"
grep -q '^  clock: realtime' "$work/thesis-6.3.2-realtime.yaml" || fail "no lock-step clock in 6.3.2 to turn into real time"
n=0
for run in "$src/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml none" "$src/scenarios/thesis-5.2.1-kinematic-cnmpc.yaml none" \
           "$src/scenarios/thesis-6.3.2-experiment-dnmpc.yaml simulated" "$work/thesis-6.3.2-realtime.yaml simulated"; do
  read -r file devices <<< "$run"
  n=$((n + 1))
  sc=$(basename "$file" .yaml)-$devices
  project=cooptest$$$n
  t0=$SECONDS
  rc=0
  COOP_DEB=$deb COOP_PROJECT=$project "$src/deploy/compose/run.sh" --devices "$devices" "$file" "$work/$sc" > "$work/$sc.log" 2>&1 || rc=$?
  cat "$work/$sc.log"
  [ $rc -eq 0 ] || { tail -20 "$work/$sc"/logs/*.log 2> /dev/null || true; fail "$sc: run.sh exited $rc"; }
  python3 - "$work/$sc/summary.json" <<'PY' || fail "$sc did not converge across the containers, or missed a deadline"
import json, sys
s = json.load(open(sys.argv[1]))
print("[compose-test] %s: converged %s at %.1f s, %d steps, %d deadline misses, cycle median %.2f ms" % (s["scenario"], s["converged"],
      s["converged_at_s"], s["steps"], s["deadline_misses"], s["cycle_time_ms"]["median"]))
sys.exit(0 if s["converged"] and s["deadline_misses"] == 0 else 1)
PY
  if [ "$devices" = simulated ]; then  # every robot's actuator and the capture were their own containers, to the end
    for who in actuator-1 actuator-2 mocap; do
      grep -q "ended: finished" "$work/$sc/logs/${project}_${who}_1.log" || fail "$sc: $who did not run to the end in its container"
    done
    grep -q "QTM 1.18 at sim:22223" "$work/$sc/logs/${project}_mocap_1.log" || fail "$sc: coop-mocap did not stream from the sim's container"
  fi
  [ -z "$(podman ps -a -q --filter "label=com.docker.compose.project=$project")" ] || fail "$sc: containers left behind"
  ! podman network exists "${project}_team" || fail "$sc: the network ${project}_team left behind"
  say "$sc: $((SECONDS - t0)) s from run.sh to its end (image build included the first time); nothing left behind"
done
say "passed"
