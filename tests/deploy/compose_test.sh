#!/usr/bin/env bash
# The compose deployment (deploy/compose/run.sh): the thesis' DNMPC (5.2.2) and CNMPC (5.2.1), each participant its
# own container on an internal network, run to convergence; nothing of the deployment left behind.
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
for sc in thesis-5.2.2-kinematic-dnmpc thesis-5.2.1-kinematic-cnmpc; do
  project=cooptest$$${sc//[^0-9]/}
  t0=$SECONDS
  rc=0
  COOP_DEB=$deb COOP_PROJECT=$project "$src/deploy/compose/run.sh" "$src/scenarios/$sc.yaml" "$work/$sc" > "$work/$sc.log" 2>&1 || rc=$?
  cat "$work/$sc.log"
  [ $rc -eq 0 ] || { tail -20 "$work/$sc"/logs/*.log 2> /dev/null || true; fail "$sc: run.sh exited $rc"; }
  python3 - "$work/$sc/summary.json" <<'PY' || fail "$sc did not converge across the containers"
import json, sys
s = json.load(open(sys.argv[1]))
print("[compose-test] %s: converged %s at %.1f s, %d steps, cycle median %.2f ms" % (s["scenario"], s["converged"], s["converged_at_s"],
      s["steps"], s["cycle_time_ms"]["median"]))
sys.exit(0 if s["converged"] else 1)
PY
  [ -z "$(podman ps -a -q --filter "label=com.docker.compose.project=$project")" ] || fail "$sc: containers left behind"
  ! podman network exists "${project}_team" || fail "$sc: the network ${project}_team left behind"
  say "$sc: $((SECONDS - t0)) s from run.sh to its end (image build included the first time); nothing left behind"
done
say "passed"
