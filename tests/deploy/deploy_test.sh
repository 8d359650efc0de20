#!/usr/bin/env bash
# The deployment tests (docs/deploy.md): the Debian package installed by apt into a fresh Debian 12 root, the
# systemd units linted there, and that root booted with systemd as PID 1 in a podman container.
#   deploy_test.sh image BUILD_DIR    build the .deb, make the root (debootstrap, cached in BUILD_DIR/deploy-test),
#                                     `apt-get install ./coop_*.deb` in it, enable the thesis' DNMPC mission, import it
#   deploy_test.sh lint BUILD_DIR     systemd-analyze verify of every unit inside that root: any output fails
#   deploy_test.sh boot BUILD_DIR     boot it: the mission runs to its end through the units and is recorded; coop
#                                     validate and a coop run inside; a SIGKILLed agent is restarted; a frozen one
#                                     (SIGSTOP) is killed by the watchdog and restarted; the journal says why
# Needs root and podman + runc + debootstrap (.ci/run installs them); exits 77 (skipped) without them. The
# container has no network (--network none): its DDS traffic stays on its own loopback.
set -euo pipefail

mode=${1:?usage: deploy_test.sh image|lint|boot BUILD_DIR}
build=$(cd "${2:?usage: deploy_test.sh image|lint|boot BUILD_DIR}" && pwd)
work=$build/deploy-test
image=localhost/coop-deploy-test
container=coop-deploy-test-$$
domain=170  # this test's DDS domain (inside the container's own network namespace)

# podman's settings for this test only (not the machine's): runc, and no default ulimits (raising NOFILE past the
# hard limit fails in a container here: "error setting rlimit type 7")
mkdir -p "$work"
printf '[containers]\ndefault_ulimits = []\n\n[engine]\nruntime = "runc"\n' > "$work/containers.conf"
export CONTAINERS_CONF=$work/containers.conf

say() { printf '[deploy-test %s] %s\n' "$(date +%T)" "$*"; }
fail() { say "FAILED: $*"; exit 1; }

if [ "$(id -u)" -ne 0 ] || ! command -v podman >/dev/null || ! command -v debootstrap >/dev/null; then
  say "skipped: needs root, podman and debootstrap (.ci/run installs them)"
  exit 77
fi

mirror() {  # the Debian mirror apt uses here
  local uri
  uri=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  [ -n "$uri" ] || uri=$(awk '/^deb / {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
  echo "${uri:-http://deb.debian.org/debian}"
}

make_image() {
  mkdir -p "$work"
  say "package: cmake --build $build --target package"
  rm -f "$build"/coop_*.deb
  cmake --build "$build" --target package > "$work/package.log" 2>&1 || { tail -20 "$work/package.log"; fail "the package did not build"; }
  local deb
  deb=$(ls "$build"/coop_*_"$(dpkg --print-architecture)".deb) || fail "no coop_*.deb in $build"
  say "package: $(basename "$deb"), $(du -h "$deb" | cut -f1)"
  dpkg-deb --info "$deb" | grep -E '^ (Depends|Recommends):' || true
  # the cross-built package declares its Depends by hand (no dpkg database in its sysroot): the same packages
  local names declared
  names=$(dpkg-deb -f "$deb" Depends | tr ',' '\n' | sed 's/ *(.*//; s/^ *//' | grep -v '^passwd$' | sort | tr '\n' ' ')
  declared=$(tr ',' '\n' < "$build/deploy/debian-runtime-depends" | sed 's/ *(.*//; s/^ *//' | grep -v '^$' | sort | tr '\n' ' ')
  [ "$names" = "$declared" ] || fail "dpkg-shlibdeps says the programs need '$names'; COOP_DEB_RUNTIME_DEPENDS (deploy/CMakeLists.txt) says '$declared'"

  # the base root: systemd and what a debootstrap'ed Debian 12 has, nothing of coop's (apt finds those)
  local base=$work/base
  if [ ! -f "$base/.complete" ]; then
    rm -rf "$base"
    say "root: debootstrap bookworm (minbase + systemd) from $(mirror)"
    debootstrap --variant=minbase --include=systemd,systemd-sysv,dbus,procps bookworm "$base" "$(mirror)" \
      > "$work/debootstrap.log" 2>&1 || { tail -20 "$work/debootstrap.log"; fail "debootstrap"; }
    cp /etc/apt/sources.list.d/debian.sources "$base/etc/apt/sources.list.d/" 2>/dev/null || true
    touch "$base/.complete"
  fi
  local root=$work/root
  rm -rf "$root"
  cp -a "$base" "$root"
  cp "$deb" "$root/tmp/"
  cp /etc/resolv.conf "$root/etc/resolv.conf"
  say "root: apt-get install ./$(basename "$deb") (its dependencies from the mirror)"
  mount --bind /proc "$root/proc"
  mount --bind /var/cache/apt/archives "$root/var/cache/apt/archives"
  local rc=0
  chroot "$root" sh -c "export DEBIAN_FRONTEND=noninteractive; apt-get update -q && apt-get install -y -q /tmp/$(basename "$deb")" \
    > "$work/install.log" 2>&1 || rc=$?
  umount "$root/var/cache/apt/archives"
  umount "$root/proc"
  [ $rc -eq 0 ] || { tail -30 "$work/install.log"; fail "apt-get install of the package"; }
  rm -f "$root/tmp/"*.deb
  chroot "$root" getent passwd coop > /dev/null || fail "the package made no user coop"
  for u in coop-agent@.service coop-sim.service coop-recorder.service coop-mission.target; do
    [ "$(chroot "$root" systemctl is-enabled "$u" 2>/dev/null || true)" != enabled ] || fail "$u is enabled by the package (it must wait for its host's configuration)"
  done

  # this host's configuration: the thesis' DNMPC (5.2.2) in simulation, on the container's loopback
  sed -i -e "s|^COOP_SCENARIO=.*|COOP_SCENARIO=/usr/share/coop/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml|" \
         -e "s|^COOP_DOMAIN=.*|COOP_DOMAIN=$domain|" -e "s|^COOP_START_TIMEOUT=.*|COOP_START_TIMEOUT=20|" \
         -e "s|^CYCLONEDDS_URI=.*|CYCLONEDDS_URI=file:///etc/coop/cyclonedds/loopback.xml|" "$root/etc/coop/coop.env"
  chroot "$root" systemctl enable coop-mission.target coop-recorder.service coop-sim.service coop-agent@1.service coop-agent@2.service \
    > /dev/null 2>&1 || fail "systemctl enable"
  # the restart checks' timings (the shipped WatchdogSec is 5 s): a drop-in, as a lab would add one
  mkdir -p "$root/etc/systemd/system/coop-.service.d"
  printf '[Service]\nWatchdogSec=2\nRestartSec=0.5\n' > "$root/etc/systemd/system/coop-.service.d/50-test.conf"
  # a mission that lasts: the thesis' DNMPC on the real-time clock (20 s of wall time)
  sed -e 's/^name: .*/name: thesis-5.2.2-realtime/' -e 's/^  clock: lockstep/  clock: realtime/' \
    "$root/usr/share/coop/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml" > "$root/etc/coop/scenarios/realtime.yaml"
  grep -q '^  clock: realtime' "$root/etc/coop/scenarios/realtime.yaml" || fail "no real-time variant of 5.2.2"
  echo coop-deploy-test > "$root/etc/hostname"
  podman rmi -f "$image" > /dev/null 2>&1 || true
  tar -C "$root" -c . | podman import - "$image" > /dev/null || fail "podman import"
  say "image: $image"
}

lint() {
  local root=$work/root
  [ -d "$root/usr/lib/systemd/system" ] || fail "no root: run 'deploy_test.sh image' first"
  local units=(coop-agent@1.service coop-cnmpc.service coop-sim.service coop-recorder.service coop-mocap.service
               coop-actuator@1.service coop-ros2-mirror.service coop-mission.target)
  local out
  out=$(SYSTEMD_LOG_COLOR=0 systemd-analyze verify --man=no --root="$root" "${units[@]}" 2>&1 || true)
  if [ -n "$out" ]; then
    echo "$out"
    fail "systemd-analyze verify said something (it exits 0 on bad directives: any line fails)"
  fi
  say "systemd-analyze verify: ${#units[@]} units, no output"
  out=$(systemd-analyze security --offline=yes --root="$root" coop-agent@1.service 2>&1 | tail -1 || true)
  say "systemd-analyze security coop-agent@1: $out"
}

in_c() { podman exec "$container" "$@"; }
show() { in_c systemctl show -P "$2" "$1"; }
wait_for() {  # wait_for SECONDS WHAT COMMAND...: until the command succeeds
  local deadline=$((SECONDS + $1)) what=$2
  shift 2
  until "$@" > /dev/null 2>&1; do
    [ $SECONDS -lt $deadline ] || fail "$what (not within the time)"
    sleep 0.2
  done
}
inactive() { [ "$(show "$1" ActiveState)" = inactive ] || [ "$(show "$1" ActiveState)" = failed ]; }
active() { [ "$(show "$1" ActiveState)" = active ]; }
all_active() { local u; for u in "$@"; do active "$u" || return 1; done; }
restarted() {  # restarted UNIT RESTARTS_BEFORE PID_BEFORE: systemd started it again, as a new process
  # NRestarts is systemd's own count of automatic restarts. The new process may already have ended by the
  # time it is polled (the team it rejoins stopped on the lost peer): then MainPID is 0, which is not a
  # failure to restart; a running one must be a new process
  local pid
  pid=$(show "$1" MainPID)
  [ "$(show "$1" NRestarts)" -gt "$2" ] && [ "$pid" != "$3" ]
}
journal_has() { in_c journalctl -u "$1" --no-pager -o cat | grep -qF "$2"; }
expect_journal() { journal_has "$1" "$2" || { in_c journalctl -u "$1" --no-pager -o short-precise | tail -25; fail "$1's journal lacks \"$2\""; }; }

boot() {
  podman image exists "$image" || fail "no image: run 'deploy_test.sh image' first"
  trap 'podman rm -f "$container" > /dev/null 2>&1 || true' EXIT
  # systemd as PID 1 on the unified cgroup hierarchy (the Pis' mode; in podman's legacy mode here restarts stall)
  podman run -d --name "$container" --systemd=always --privileged --cgroupns=private --network none "$image" \
    /bin/sh -c 'umount -R /sys/fs/cgroup && mount -t cgroup2 cgroup2 /sys/fs/cgroup && exec /sbin/init' > /dev/null
  local t0=$SECONDS state=""
  while :; do
    state=$(in_c systemctl is-system-running --wait 2>/dev/null || true)
    case "$state" in running|degraded) break ;; esac
    [ $((SECONDS - t0)) -lt 60 ] || fail "the container did not boot (state '$state')"
    sleep 0.3
  done
  say "booted: $state in $((SECONDS - t0)) s"
  [ "$state" = running ] || { in_c systemctl list-units --failed --no-pager; fail "units failed at boot"; }

  # 1. the mission enabled at boot runs to its end through the units and is recorded
  local mission=(coop-recorder.service coop-sim.service coop-agent@1.service coop-agent@2.service)
  for u in "${mission[@]}"; do wait_for 90 "$u ends" inactive "$u"; done
  for u in "${mission[@]}"; do
    local r s
    r=$(show "$u" Result)
    s=$(show "$u" ExecMainStatus)
    [ "$r" = success ] && [ "$s" = 0 ] || { in_c journalctl -u "$u" --no-pager | tail -20; fail "$u: Result=$r ExecMainStatus=$s"; }
    say "$u: inactive, Result=$r, exit $s"
  done
  expect_journal coop-agent@1.service "agent-1: ended: finished: last cycle"
  expect_journal coop-sim.service "sim: ended: finished"
  expect_journal coop-recorder.service "coop record: ended: converged"
  local summary
  summary=$(in_c sh -c 'ls /var/lib/coop/runs/thesis-5.2.2-kinematic-dnmpc-*/summary.json')
  podman cp "$container:$summary" "$work/summary.json"
  python3 - "$work/summary.json" <<'PY' || fail "the recorded run did not converge"
import json, sys
s = json.load(open(sys.argv[1]))
print("[deploy-test] recorded: converged %s at %.1f s, %d steps, %d solver failures" % (s["converged"], s["converged_at_s"], s["steps"], s["solver_failures"]))
sys.exit(0 if s["converged"] and s["steps"] == 200 and s["solver_failures"] == 0 else 1)
PY
  [ "$(in_c stat -c %U "$(dirname "$summary")")" = coop ] || fail "the run is not the user coop's"

  # 2. the package's programs by hand: coop validate, one short coop run (its own loopback profile)
  in_c coop validate /usr/share/coop/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml /etc/coop/scenarios/mission.yaml > /dev/null \
    || fail "coop validate in the container"
  in_c coop run /usr/share/coop/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml --out /tmp/by-hand --no-report -q --domain $((domain + 1)) \
    || fail "coop run in the container"
  say "coop validate and coop run in the container: ok"

  # 3. a killed agent is restarted; 4. a frozen one is killed by the watchdog and restarted
  in_c sed -i 's|^COOP_SCENARIO=.*|COOP_SCENARIO=/etc/coop/scenarios/realtime.yaml|' /etc/coop/coop.env
  local agent=coop-agent@2.service
  for fault in KILL STOP; do
    in_c systemctl reset-failed > /dev/null 2>&1 || true
    in_c systemctl start --no-block coop-mission.target
    wait_for 60 "every mission unit is up ($fault)" all_active "${mission[@]}"
    sleep 2  # the run is under way
    local pid restarts
    pid=$(show $agent MainPID)
    restarts=$(show $agent NRestarts)
    in_c kill -$fault "$pid"
    say "$agent: kill -$fault $pid"
    wait_for 30 "$agent restarted after SIG$fault" restarted "$agent" "$restarts" "$pid"
    say "$agent: restarted (NRestarts $(show $agent NRestarts), MainPID $(show $agent MainPID))"
    if [ $fault = KILL ]; then
      expect_journal $agent "Main process exited, code=killed, status=9/KILL"
    else
      expect_journal $agent "Watchdog timeout"
      expect_journal $agent "Failed with result 'watchdog'"
    fi
    # the rest of the team stopped on the lost peer, safely, and said so
    wait_for 30 "the sim ends after SIG$fault" inactive coop-sim.service
    expect_journal coop-sim.service "lost participant agent-2"
    # at warning priority or worse (the participants prefix their lines with the syslog priority on the journal)
    in_c journalctl -u coop-sim.service -p warning --no-pager -o cat | grep -qF "lost participant agent-2" \
      || fail "the sim's lost-peer line is not a warning in the journal"
    in_c journalctl -u $agent --no-pager -o short-precise | grep -E "KILL|ABRT|Watchdog|watchdog|Scheduled restart" | sed 's/^/    /' || true
    in_c systemctl stop coop-mission.target "${mission[@]}" > /dev/null 2>&1 || true
  done
  say "boot test passed"
}

case "$mode" in
  image) make_image ;;
  lint) lint ;;
  boot) boot ;;
  *) fail "unknown mode $mode" ;;
esac
