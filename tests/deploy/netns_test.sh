#!/usr/bin/env bash
# Several hosts on one machine: each participant in its own network namespace, the namespaces joined by a bridge
# (robots and the host on a LAN), no `coop` parent: the participants as their units start them, `coop record`
# beside them (docs/deploy.md, "Several hosts").
#   netns_test.sh lan BUILD_DIR      the LAN profile (multicast discovery): the thesis' DNMPC runs to its end and
#                                    gives the same trajectory as the run in one process
#   netns_test.sh wifi BUILD_DIR     the WiFi profile (unicast peers) with multicast dropped on the bridge: the same;
#                                    and the control: the LAN profile finds no peer on that bridge
#   netns_test.sh linkcut BUILD_DIR  robot 2's link cut mid-run (real-time clock): every participant stops, naming
#                                    it, within 3 periods; the link back: a new mission runs to its end, the other
#                                    hosts untouched
#   netns_test.sh partition BUILD_DIR  a 3-robot team (real-time clock) split in two mid-run, {host, robot 1} and
#                                    {robot 2, robot 3}: every participant on both sides stops (exit 3), naming
#                                    whom it lost, within 3 periods; none hangs
#   netns_test.sh impaired BUILD_DIR DELAY_S LOSS [EXPECT]
#                                    robot 2's link with a one-way delay and a loss (coop_link_emulator: this kernel
#                                    has no netem), the real-time clock: prints converged, deadline misses, cycle
#                                    times; EXPECT=clean fails on more than one deadline miss in 40 periods, a cycle (p90) longer than the
#                                    period, a collision, a bound broken or a step without a plan; EXPECT=stops
#                                    asks that the team stop (exit 3), agent 2 saying it cannot follow
# Needs root and iproute2 (exit 77 without). Every namespace, link and process is the test's own and removed at
# its end; the bridge has no route out.
set -euo pipefail

mode=${1:?usage: netns_test.sh lan|wifi|linkcut BUILD_DIR}
build=$(cd "${2:?usage: netns_test.sh lan|wifi|linkcut BUILD_DIR}" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
bin=$build/bin
tag=cn$$                        # namespace and link names: short (IFNAMSIZ is 16)
case "$mode" in
  lan) domain=171 ;; wifi) domain=172 ;; linkcut) domain=173 ;; impaired) domain=174 ;; partition) domain=175 ;;
  *) echo "unknown mode $mode" >&2; exit 2 ;;
esac
link_delay=${3:-0}
link_loss=${4:-0}
expect=${5:-}
scenario=$src/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml
agents=(1 2)
[ "$mode" != partition ] || { scenario=$src/scenarios/team-3-kinematic-dnmpc.yaml; agents=(1 2 3); }
hosts=(host)                    # host: the sim and the recorder; robotN: agent N
declare -A address=([host]=10.77.0.1)
for a in "${agents[@]}"; do hosts+=("robot$a"); address[robot$a]=10.77.0.$((10 + a)); done

say() { printf '[netns-test %s] %s\n' "$(date +%T)" "$*"; }
if [ "$(id -u)" -ne 0 ] || ! command -v ip > /dev/null; then
  say "skipped: needs root and iproute2"
  exit 77
fi
work=$(mktemp -d "/tmp/coop-netns-$mode-XXXXXX")
fail() { say "FAILED: $*"; for f in "$work"/*.log; do echo "--- $f"; tail -15 "$f"; done; exit 1; }

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2> /dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2> /dev/null || true; done
  for h in "${hosts[@]}" lan; do ip netns del "$tag-$h" 2> /dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT

# the LAN: a bridge in a namespace of its own; each host a namespace with eth0 on it
ip netns add "$tag-lan"
ip -n "$tag-lan" link add br0 type bridge
ip -n "$tag-lan" link set br0 up
for h in "${hosts[@]}"; do
  ip netns add "$tag-$h"
  if [ "$mode" = impaired ] && [ "$h" = robot2 ]; then
    # robot 2's link through the emulator: a TAP on the bridge, a TAP as its eth0
    "$build/tests/coop_link_emulator" "$tag-lan" "$tag-$h" "$tag-$h" eth0 "$link_delay" "$link_loss" "$work/link-ready" \
      2> "$work/link.log" &
    pids+=($!)
    for _ in $(seq 100); do [ -f "$work/link-ready" ] && break; sleep 0.05; done
    [ -f "$work/link-ready" ] || fail "the link emulator did not start"
  else
    ip link add "$tag-$h" type veth peer name eth0 netns "$tag-$h"
    ip link set "$tag-$h" netns "$tag-lan"
  fi
  ip -n "$tag-lan" link set "$tag-$h" master br0 up
  ip -n "$tag-$h" addr add "${address[$h]}/24" dev eth0
  ip -n "$tag-$h" link set eth0 up
  ip -n "$tag-$h" link set lo up
  ip -n "$tag-$h" route add 224.0.0.0/4 dev eth0   # multicast leaves by eth0; no default route: nothing leaves the LAN
done

# the Cyclone profiles: the shipped ones, with this LAN's interface (eth0, as shipped) and addresses
lan_profile=$work/lan.xml
cp "$src/deploy/cyclonedds/lan-multicast.xml" "$lan_profile"
grep -q 'name="eth0"' "$lan_profile" || fail "the LAN profile does not name eth0"
wifi_profile=$work/wifi.xml
peers=""
for h in "${hosts[@]}"; do peers+="        <Peer Address=\"${address[$h]}\"/>\n"; done
sed -e 's/name="wlan0"/name="eth0"/' -e '/<Peer Address=/d' "$src/deploy/cyclonedds/wifi-unicast.xml" \
  | awk -v peers="$peers" '/<Peers>/ {print; printf "%s", peers; next} {print}' > "$wifi_profile"
grep -q '<AllowMulticast>false' "$wifi_profile" || fail "the WiFi profile allows multicast"

in_host() {  # in_host HOST PROFILE LOG PROGRAM ARGS...: start a participant on that host
  local h=$1 profile=$2 log=$3
  shift 3
  ip netns exec "$tag-$h" env -i CYCLONEDDS_URI="file://$profile" PATH=/usr/bin:/bin "$@" > "$work/$log" 2>&1 &
  pids+=($!)
}
team=()
start_team() {  # start_team PROFILE SCENARIO NAME [--without-recorder]: the recorder, the agents, the sim
  local profile=$1 sc=$2 name=$3 extra=${4:-}
  local common=(--scenario "$sc" --domain "$domain" --start-timeout "${start_timeout:-60}")
  local first=${#pids[@]}
  [ -n "$extra" ] || in_host host "$profile" "$name-record.log" "$bin/coop" record "${common[@]}" --runs-dir "$work/runs-$name" --no-report
  local a
  for a in "${agents[@]}"; do in_host "robot$a" "$profile" "$name-agent-$a.log" "$bin/coop-agent" "${common[@]}" --agent "$a"; done
  # shellcheck disable=SC2086
  in_host host "$profile" "$name-sim.log" "$bin/coop-sim" "${common[@]}" $extra
  team=("${pids[@]:$first}")
}
realtime=$work/realtime.yaml
make_realtime_variant() {  # the scenario on the real-time clock, with the 5 mm margin its delay needs (docs/dds.md)
  sed -e 's/^  clock: lockstep/  clock: realtime/' "$scenario" > "$realtime"
  printf 'controller:\n  obstacle_margin: 0.005\n' >> "$realtime"
}
start_running_team() {  # start_running_team NAME: the real-time variant's team, 2 s into its run
  make_realtime_variant
  start_team "$lan_profile" "$realtime" "$1"
  for _ in $(seq 600); do grep -q "coop-sim: running" "$work/$1-sim.log" && break; sleep 0.05; done
  grep -q "coop-sim: running" "$work/$1-sim.log" || fail "the real-time run did not start"
  sleep 2
}
stopped_within_3_periods() {  # stopped_within_3_periods CUT_NS LOG...: each log's first stop line at most 0.3 s after
  python3 - "$@" <<'PY'
import datetime, re, sys
cut = int(sys.argv[1]) / 1e9
worst = 0.0
for log in sys.argv[2:]:
    for line in open(log):
        if "lost participant" in line or "Stop from" in line:
            t = datetime.datetime.strptime(re.match(r"\[([^\]]+)\]", line).group(1), "%Y-%m-%d %H:%M:%S.%f").timestamp()
            print("[netns-test] %s: stopped %.3f s after the fault (3 periods: 0.3 s)" % (log.rsplit("/", 1)[1], t - cut))
            worst = max(worst, t - cut)
            break
    else:
        print("[netns-test] %s: no stop line" % log)
        sys.exit(1)
sys.exit(0 if worst <= 0.3 else 1)
PY
}
codes=()
wait_team() {  # wait_team SECONDS: every process of the team ends (killed after SECONDS); their exit codes in codes
  local deadline=$((SECONDS + $1)) p rc
  codes=()
  for p in "${team[@]}"; do
    while kill -0 "$p" 2> /dev/null && [ $SECONDS -lt $deadline ]; do sleep 0.05; done
    kill -KILL "$p" 2> /dev/null || true
    rc=0
    wait "$p" || rc=$?
    codes+=("$rc")
  done
}
expect_like_one_process() {  # expect_like_one_process NAME: its recorded run converged, the same as in one process
  local run
  run=$(ls -d "$work/runs-$1"/thesis-5.2.2-kinematic-dnmpc-*) || fail "no run recorded"
  # the run in one process in the participants' environment (env -i, as they start): OpenBLAS picks its kernels
  # by the CPU unless OPENBLAS_CORETYPE says otherwise, and Ipopt's first step in another kernel differs in
  # its last digits, which the closed loop amplifies to ~1e-9
  [ -d "$work/inproc" ] || env -i PATH=/usr/bin:/bin "$bin/coop" run "$scenario" --transport inproc --out "$work/inproc" --no-report -q \
    || fail "the run in one process"
  python3 - "$run" "$work/inproc" <<'PY' || fail "the run across namespaces differs from the run in one process"
import csv, json, sys
a, b = sys.argv[1], sys.argv[2]
s = json.load(open(a + "/summary.json"))
def rows(d):
    with open(d + "/trajectory.csv") as f:
        return list(csv.DictReader(f))
ra, rb = rows(a), rows(b)
cols = [c for c in ra[0] if c.startswith("agent") and "-" not in c]
worst = max(abs(float(x[c]) - float(y[c])) for x, y in zip(ra, rb) for c in cols if x[c] and y[c])
print("[netns-test] recorded: converged %s at %.1f s, %d rows, largest difference from the run in one process %.1e, "
      "cycle median %.2f ms" % (s["converged"], s["converged_at_s"], len(ra), worst, s["cycle_time_ms"]["median"]))
sys.exit(0 if s["converged"] and len(ra) == len(rb) and worst <= 1e-9 else 1)
PY
}

case "$mode" in
  lan|wifi)
    profile=$lan_profile
    if [ "$mode" = wifi ]; then
      profile=$wifi_profile
      # the bridge forwards no multicast (no snooping: every group unknown; no port floods unknown multicast)
      ip -n "$tag-lan" link set br0 type bridge mcast_snooping 0
      for h in "${hosts[@]}"; do ip -n "$tag-lan" link set "$tag-$h" type bridge_slave mcast_flood off; done
      # the control: on this bridge the LAN profile finds no peer (the same team would run to its end)
      start_timeout=3 start_team "$lan_profile" "$scenario" control --without-recorder
      wait_team 30
      [ "${codes[*]}" = "3 3 3" ] || fail "with multicast dropped the LAN profile's team exited ${codes[*]} (3 3 3: no peer found)"
      say "control: with multicast dropped on the bridge the LAN profile finds no peer (each gave up after 3 s)"
    fi
    t0=$SECONDS
    start_team "$profile" "$scenario" run
    wait_team 120
    say "the thesis' DNMPC across ${#hosts[@]} namespaces ($mode profile): exit codes ${codes[*]} in $((SECONDS - t0)) s"
    [ "${codes[*]}" = "0 0 0 0" ] || fail "every participant exits 0"
    expect_like_one_process run
    ;;
  linkcut)
    start_running_team cut
    cut_ns=$(date +%s%N)
    ip -n "$tag-lan" link set "$tag-robot2" down
    say "robot 2's link cut"
    wait_team 30
    say "exit codes (recorder, agent 1, agent 2, sim): ${codes[*]}"
    [ "${codes[*]}" = "3 3 3 3" ] || fail "every participant ends with exit 3 (stopped), none hangs: ${codes[*]}"
    grep -q "lost participant agent-2" "$work/cut-sim.log" || fail "the sim does not name agent-2"
    grep -q "lost participant" "$work/cut-agent-2.log" || fail "agent 2 does not say it lost its peers"
    stopped_within_3_periods "$cut_ns" "$work/cut-sim.log" "$work/cut-agent-2.log" || fail "the team did not stop within 3 periods of the cut"
    ip -n "$tag-lan" link set "$tag-robot2" up
    say "robot 2's link back up: a new mission, the other hosts as they were"
    start_team "$lan_profile" "$scenario" again
    wait_team 120
    [ "${codes[*]}" = "0 0 0 0" ] || fail "the next mission after the link came back: exit codes ${codes[*]}"
    expect_like_one_process again
    ;;
  partition)
    start_running_team split
    # the switch split in two: robots 2 and 3 move to a bridge of their own
    ip -n "$tag-lan" link add br1 type bridge
    ip -n "$tag-lan" link set br1 up
    cut_ns=$(date +%s%N)
    for h in robot2 robot3; do ip -n "$tag-lan" link set "$tag-$h" master br1; done
    say "the LAN split: {host, robot1} | {robot2, robot3}"
    wait_team 30
    say "exit codes (recorder, agents 1-3, sim): ${codes[*]}"
    [ "${codes[*]}" = "3 3 3 3 3" ] || fail "every participant ends with exit 3 (stopped), none hangs: ${codes[*]}"
    stopped_within_3_periods "$cut_ns" "$work"/split-sim.log "$work"/split-agent-1.log "$work"/split-agent-2.log \
      "$work"/split-agent-3.log || fail "a side did not stop within 3 periods of the split, or did not say why"
    ;;
  impaired)
    make_realtime_variant
    start_team "$lan_profile" "$realtime" impaired
    wait_team 90
    if [ "$expect" = stops ]; then
      # the chain over the link longer than the period: robot 2's commands always late, the follower left
      # behind for good; the team stops, naming it, rather than the leader dragging the object away
      say "robot 2's link $link_delay s one way: exit codes (recorder, agent 1, agent 2, sim): ${codes[*]}"
      [ "${codes[*]}" = "3 3 3 3" ] || fail "every participant ends with exit 3 (stopped): ${codes[*]}"
      grep -q "Stop from agent-2: agent-2: no plan left: it cannot follow the leader's plan" "$work/impaired-sim.log" ||
        fail "the sim does not say that agent 2 could not follow"
      say "passed"
      exit 0
    fi
    run=$(ls -d "$work/runs-impaired"/thesis-5.2.2-kinematic-dnmpc-* 2> /dev/null || true)
    [ -n "$run" ] || fail "no run recorded (exit codes ${codes[*]})"
    python3 - "$run/summary.json" "$link_delay" "$link_loss" "${codes[*]}" "$expect" <<'PY' || fail "not clean at this delay and loss"
import json, sys
s = json.load(open(sys.argv[1]))
delay, loss, codes, expect = float(sys.argv[2]), float(sys.argv[3]), sys.argv[4], sys.argv[5]
solves = s["solve_time_ms"]
print("[netns-test] robot 2's link: %.0f ms one way, %.0f %% loss: exit codes %s; converged %s (at %s s); %d deadline misses; "
      "cycle median %.1f / p90 %.1f / max %.1f ms; min clearance %.1f mm; bound violation %.1e; %d steps without a plan; "
      "grasp error %.1f mm / %.3f rad"
      % (delay * 1e3, loss * 100, codes, s["converged"], s.get("converged_at_s"), s["deadline_misses"],
         s["cycle_time_ms"]["median"], s["cycle_time_ms"]["p90"], s["cycle_time_ms"]["max"], s["min_obstacle_clearance"] * 1e3, s["max_bound_violation"],
         s["stops"], s["max_grasp_error"]["position"] * 1e3, s["max_grasp_error"]["angle"]))
# clean: at most one period in 40 short of a command (2 % loss costs a period now and then: a sample and its
# repair both lost; docs/deploy.md), no collision, no bound broken, every participant ended well (the
# recorder's own exit is the task's verdict: the margin makes 5.2.2 converge later than its 20 s)
participants_ok = codes.split()[1:] == ["0", "0", "0"] and codes.split()[0] in ("0", "1")
# and the chain (state out, every command back) within the 0.1 s period at p90
# and every robot moved on a plan of its own at every step (no follower left standing: "stops")
clean = (s["deadline_misses"] <= s["steps"] // 40 and s["cycle_time_ms"]["p90"] <= 100.0 and s["min_obstacle_clearance"] > 0
         and s["max_bound_violation"] <= 1e-9 and s["stops"] == 0 and participants_ok)
sys.exit(0 if expect != "clean" or clean else 1)
PY
    ;;
esac
say "passed"
