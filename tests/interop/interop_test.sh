#!/usr/bin/env bash
# A DDS nobody here wrote: eProsima Fast DDS 2.9 (coop_fastdds_peer, types from fastddsgen) beside coop's
# Cyclone participants (docs/interop.md). Each case in a network namespace of its own (lo, and for `leak` a
# veth pair, no route out), bounded in time:
#   interop_test.sh BUILD_DIR echo      Fast DDS reads every topic of three real runs (kinematic, dynamic, through
#                                       the devices): each sample coop echo heard in cycles 0..9, field for field,
#                                       one instance per key, the fragmented ObjectPlan included
#   interop_test.sh BUILD_DIR commands  a command Fast DDS writes with a recorded Cyclone command's fields is taken
#                                       as the original was; a malformed one is dropped, named and counted
#   interop_test.sh BUILD_DIR estop     an operator's e-stop from Fast DDS stops the real-time team within 3 periods
#   interop_test.sh BUILD_DIR leak      with both profiles no RTPS frame reaches a second interface; an unpinned
#                                       Fast DDS does (the probe works)
#   interop_test.sh BUILD_DIR ros2      coop-ros2-mirror's rt/coop/* topics, read by Fast DDS with the types ROS 2
#                                       builds from deploy/ros2/coop_msgs: every valid sample, field for field
# Needs root (unshare -n), python3 and the Fast DDS peer (exit 77 without).
set -euo pipefail
build=$(cd "${1:?usage: interop_test.sh BUILD_DIR echo|commands|estop|leak|ros2}" && pwd)
what=${2:?usage: interop_test.sh BUILD_DIR echo|commands|estop|leak|ros2}
src=$(cd "$(dirname "$0")/../.." && pwd)
say() { printf '[interop-test %s] %s\n' "$(date +%T)" "$*"; }
fail() { say "FAILED: $*"; exit 1; }
coop=$build/bin/coop
peer=$build/bin/coop_fastdds_peer
if [ "$(id -u)" -ne 0 ] || ! command -v python3 > /dev/null || [ ! -x "$peer" ]; then
  say "skipped: needs root (unshare -n), python3 and $peer (libfastrtps-dev, fastddsgen)"
  exit 77
fi
if [ -z "${COOP_IN_NETNS:-}" ]; then  # again, inside a network namespace of its own
  exec unshare -n env COOP_IN_NETNS=1 "$0" "$@"
fi
ip link set lo up
work=$(mktemp -d /tmp/coop-interop-test-XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
export CYCLONEDDS_URI=file://$src/deploy/cyclonedds/loopback.xml
export FASTRTPS_DEFAULT_PROFILES_FILE=$src/deploy/fastdds/loopback.xml
cd "$work"  # Fast DDS also loads a DEFAULT_FASTRTPS_PROFILES.xml from the working directory: none here

# the two listeners on DOMAIN (coop echo checking against SCENARIO, and Fast DDS): NAME.cyclone.jsonl, NAME.fastdds.jsonl
# With mirror=1 also coop-ros2-mirror and a Fast DDS reader of its topics as ROS 2 reads them: NAME.ros2.jsonl
mirror=0
listen() {
  local name=$1 domain=$2 scenario=$3
  "$coop" echo --domain "$domain" --scenario "$scenario" --seconds 240 > "$name.cyclone.jsonl" 2> "$name.echo.log" &
  echo_pid=$!
  "$peer" "$domain" echo 240 > "$name.fastdds.jsonl" 2> "$name.peer.log" &
  peer_pid=$!
  pids+=("$echo_pid" "$peer_pid")
  listeners=("$echo_pid" "$peer_pid")
  if [ "$mirror" = 1 ]; then
    "$build/bin/coop-ros2-mirror" --scenario "$scenario" --domain "$domain" > "$name.mirror.log" 2>&1 &
    mirror_pid=$!
    "$peer" "$domain" ros2-echo 240 > "$name.ros2.jsonl" 2> "$name.ros2-peer.log" &
    listeners+=($!)
    pids+=("$mirror_pid" "${listeners[2]}")
  fi
}
stop_listening() {
  if [ "$mirror" = 1 ]; then  # the mirror ends by itself after the team's Stop
    wait "$mirror_pid" || fail "coop-ros2-mirror ended badly: $(cat "$1.mirror.log")"
    grep -q "coop-ros2-mirror: ended: .* 0 not (invalid)" "$1.mirror.log" || fail "the mirror: $(cat "$1.mirror.log")"
  fi
  sleep 1  # the last samples on their way
  kill -INT "${listeners[@]}"
  for p in "${listeners[@]}"; do wait "$p" || fail "a listener of the $1 run ended badly: $(cat "$1".*.log)"; done
}

# A run the listeners hear from its first cycle: the participants as their units start them, the recorder
# (coop record, which the sim waits for) 2 s after them, so that every writer of the team has matched both
# listeners before the first sample (a reader that matches a writer late misses what it wrote before).
#   heard_run NAME DOMAIN SCENARIO   -> NAME.cyclone.jsonl, NAME.fastdds.jsonl, NAME/<run>/summary.json
heard_run() {
  local name=$1 domain=$2 scenario=$3 team=()
  listen "$name" "$domain" "$scenario"
  "$build/bin/coop-sim" --scenario "$scenario" --domain "$domain" > "$name.sim.log" 2>&1 &
  team+=($!)
  for a in $(sed -nE 's/^  - id: ([0-9]+).*/\1/p' "$scenario"); do  # the agents' ids
    "$build/bin/coop-agent" --scenario "$scenario" --domain "$domain" --agent "$a" > "$name.agent-$a.log" 2>&1 &
    team+=($!)
  done
  pids+=("${team[@]}")
  sleep 2
  "$coop" record --scenario "$scenario" --domain "$domain" --runs-dir "$work/$name" --no-report > "$name.record.log" 2>&1 ||
    { cat "$name.record.log" "$name.sim.log"; fail "the $name run"; }
  for p in "${team[@]}"; do wait "$p" || fail "a participant of the $name run ended badly (see $name.*.log)"; done
  stop_listening "$name"
}

# A run through coop run (NAME/summary.json), heard by both listeners; not gated on them (see heard_run).
observed_run() {
  local name=$1 domain=$2 scenario=$3; shift 3
  listen "$name" "$domain" "$scenario"
  sleep 1.5
  "$coop" run "$scenario" --quiet --no-report --domain "$domain" --out "$work/$name" "$@" > "$name.run.log" 2>&1 ||
    { cat "$name.run.log"; fail "the $name run"; }
  stop_listening "$name"
}

# kinematic.yaml: the thesis' 5.2.2 with a horizon of 30 (its 3 makes plans of 256 bytes: not fragmented)
long_horizon_scenario() {
  sed 's/^horizon: .*/horizon: 30/' "$src/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml" > kinematic.yaml
  grep -q '^horizon: 30' kinematic.yaml || fail "the scenario has no horizon to set"
}

case "$what" in
  echo)
    long_horizon_scenario
    heard_run kinematic 210 kinematic.yaml
    heard_run dynamic 211 "$src/scenarios/thesis-5.1.2-dynamic-dnmpc.yaml"
    # the run through the devices (motion capture frames, actuator statuses) as coop run starts it: the listeners
    # may match its writers a few cycles in, so its samples are compared from cycle 100
    observed_run devices 212 "$src/scenarios/thesis-6.3.2-experiment-dnmpc.yaml" --devices simulated
    python3 "$src/tests/interop/same_samples.py" 10 kinematic dynamic devices:100 || fail "Fast DDS did not read what coop sent" ;;
  commands)
    scenario=$src/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml
    # a real command, as Cyclone carried it from agent-1 in cycle 0, checked as the sim checks it
    "$coop" echo --domain 213 --scenario "$scenario" --seconds 60 coop_AgentCommand > recorded.jsonl 2> echo.log &
    echo_pid=$!; pids+=("$echo_pid")
    sleep 1
    "$coop" run "$scenario" --quiet --no-report --domain 213 --out "$work/run" > run.log 2>&1 || { cat run.log; fail "the run"; }
    sleep 0.5; kill -INT "$echo_pid"; wait "$echo_pid" || true
    # Fast DDS writes that command, then the same one cycle on with a value too many, then a third, valid
    python3 - recorded.jsonl > fastdds-commands.jsonl <<'PY' || fail "no valid command of agent-1 at cycle 0 in the record"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
first = next(l for l in lines if l["sample"]["agent_id"] == 1 and l["sample"]["cycle"] == 0)
assert first.get("valid") is True, first
print(json.dumps(first))
bad = json.loads(json.dumps(first)); bad["sample"]["cycle"] = 1; bad["sample"]["values"].append(0.0)
print(json.dumps(bad))
ok = json.loads(json.dumps(first)); ok["sample"]["cycle"] = 2
print(json.dumps(ok))
PY
    "$coop" echo --domain 214 --scenario "$scenario" --count 3 --seconds 30 coop_AgentCommand > taken.jsonl 2> echo2.log &
    echo_pid=$!; pids+=("$echo_pid")
    sleep 1
    "$peer" 214 commands fastdds-commands.jsonl 2> peer.log || { cat peer.log; fail "the Fast DDS peer wrote no command"; }
    wait "$echo_pid" || fail "coop echo: $(cat echo2.log)"
    grep -q "coop echo: 3 samples, 1 dropped (last: AgentCommand 1: 7 values, expected 6)" echo2.log ||
      fail "coop echo did not count the malformed command: $(cat echo2.log)"
    python3 - fastdds-commands.jsonl taken.jsonl <<'PY' || fail "the Fast DDS commands were not taken as Cyclone's"
import json, sys
sent = [json.loads(l) for l in open(sys.argv[1])]
taken = [json.loads(l) for l in open(sys.argv[2])]
assert len(taken) == 3, "coop echo heard %d of the 3 commands" % len(taken)
for s, t in zip(sent, taken):
    assert s["sample"] == t["sample"], "fields changed on the way: %s vs %s" % (s["sample"], t["sample"])
assert taken[0].get("valid") is True, "the recorded command from Fast DDS was dropped: %s" % taken[0]
assert "values" in taken[1].get("dropped", ""), "the malformed command was not dropped for its values: %s" % taken[1]
assert taken[2].get("valid") is True, "the command after the malformed one was dropped: %s" % taken[2]
print("[interop-test] the recorded command from Fast DDS: taken, field for field; the malformed one dropped: %s" % taken[1]["dropped"])
PY
    ;;
  estop)
    # the real-time clock: a period is 0.1 s of the wall clock (lock-step cycles would not measure it)
    sed 's/clock: lockstep/clock: realtime/' "$src/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml" > realtime.yaml
    grep -q 'clock: realtime' realtime.yaml || fail "the scenario has no clock to set"
    "$coop" echo --domain 215 --scenario realtime.yaml --seconds 120 coop_TrueState coop_Stop coop_ParticipantStatus > heard.jsonl 2> echo.log &
    echo_pid=$!; pids+=("$echo_pid")
    "$peer" 215 stop lab-operator "e-stop from Fast DDS" 20 > stop.jsonl 2> peer.log &
    peer_pid=$!; pids+=("$peer_pid")
    sleep 1
    set +e
    "$coop" run realtime.yaml --quiet --no-report --domain 215 --out "$work/run" > run.log 2>&1
    rc=$?
    set -e
    wait "$peer_pid" || { cat peer.log; fail "the Fast DDS peer sent no e-stop"; }
    sleep 0.5; kill -INT "$echo_pid"; wait "$echo_pid" || true
    [ "$rc" -eq 3 ] || { cat run.log; fail "coop run ended $rc, not 3 (the team stopped)"; }
    grep -q "operator:lab-operator stopped the team: e-stop from Fast DDS" run.log || { cat run.log; fail "coop run did not name the operator's e-stop"; }
    grep -q "sim: Stop from operator:lab-operator: e-stop from Fast DDS: stopping" "$work/run/logs/sim.log" ||
      { cat "$work/run/logs/sim.log"; fail "the sim did not stop for the operator's e-stop"; }
    python3 - stop.jsonl heard.jsonl <<'PY' || fail "the team did not stop within 3 periods of the e-stop"
import json, sys
sent = json.loads(open(sys.argv[1]).readline())["stop_sent_at_cycle"]
heard = [json.loads(l) for l in open(sys.argv[2])]
last = max(l["sample"]["cycle"] for l in heard if l["topic"] == "coop_TrueState")
stops = [l for l in heard if l["topic"] == "coop_Stop" and l["sample"]["source"] == "operator:lab-operator"]
assert stops and stops[0].get("valid") is True, "the operator's Stop was not taken: %s" % stops
sim = [l["sample"] for l in heard if l["topic"] == "coop_ParticipantStatus" and l["sample"]["name"] == "sim"]
assert sim and sim[-1]["state"] == 3 and sim[-1]["last_cycle"] <= sent + 3, "the sim's last status (STOPPED): %s" % sim[-1:]
print("[interop-test] e-stop sent at cycle %d, the plant's last cycle %d (%d periods)" % (sent, last, last - sent))
assert last - sent <= 3, "the plant ran %d periods past the e-stop" % (last - sent)
PY
    ;;
  leak)
    # a second interface in this namespace (a veth pair, both ends here, an address, no route out): what it
    # carries is counted while a run and the Fast DDS reader are on, pinned by their profiles
    ip link add coop-v0 type veth peer name coop-v1
    ip addr add 198.51.100.1/24 dev coop-v0
    ip addr add 198.51.100.2/24 dev coop-v1
    ip link set coop-v0 up; ip link set coop-v1 up
    sniffing() {  # sniffing OUT COMMAND...: the RTPS frames on coop-v0 while COMMAND runs
      local out=$1; shift
      python3 "$src/tests/deploy/sniff.py" coop-v0 RTPS "$out" &
      local sniffer=$!
      while [ ! -f "$out.ready" ]; do sleep 0.05; done
      "$@" || true
      touch "$out.stop"
      wait $sniffer
    }
    # heard from its first cycle (heard_run): a run through coop run can end (0.5 s) before a Fast DDS reader
    # on a loaded host has matched its writers, and then the reader has nothing (seen in CI)
    sniffing pinned.count heard_run pinned 216 "$src/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml"
    read -r frames pinned < pinned.count
    say "pinned: $frames frames on a second interface during a run with Fast DDS reading, $pinned RTPS"
    compgen -G "$work/pinned/*/summary.json" > /dev/null || fail "the pinned run wrote no summary: $(cat pinned.record.log)"
    [ -s pinned.fastdds.jsonl ] || fail "the pinned run's Fast DDS reader read nothing: $(cat pinned.peer.log)"
    unpinned_peer() { env -u FASTRTPS_DEFAULT_PROFILES_FILE "$peer" --unpinned 217 echo 4 > /dev/null 2> unpinned.log; }
    sniffing unpinned.count unpinned_peer
    read -r frames unpinned < unpinned.count
    say "control: $frames frames, $unpinned RTPS from Fast DDS without the profile"
    [ "$unpinned" -gt 0 ] || fail "the probe saw no RTPS frame from an unpinned Fast DDS: it does not work"
    [ "$pinned" -eq 0 ] || fail "$pinned RTPS frames left the loopback interface" ;;
  ros2)
    # coop-ros2-mirror beside a run heard from its first cycle, and beside a run through the devices (its actuator
    # statuses; compared from cycle 100): what Fast DDS reads on rt/coop/*, as ROS 2 types, is what coop sent
    mirror=1
    long_horizon_scenario
    heard_run kinematic 218 kinematic.yaml
    observed_run devices 219 "$src/scenarios/thesis-6.3.2-experiment-dnmpc.yaml" --devices simulated
    python3 "$src/tests/interop/same_samples.py" --ros2 100000 kinematic devices:100 || fail "ROS 2 did not read what coop sent" ;;
  *) fail "unknown case $what" ;;
esac
say "passed: $what"
