#!/usr/bin/env bash
# DDS Security on every participant (docs/security.md), each case in its own network namespace (only `lo`, no
# route out) and bounded in time:
#   security_test.sh BUILD_DIR run        the secure 5.2.2 run gives the plain run's numbers; payload encrypted
#   security_test.sh BUILD_DIR intruders  a participant without credentials, one from another CA, one without
#                                         the grant, one with forged and one with expired permissions: none
#                                         reaches the sim, the run is the plain run, each refusal named
#   security_test.sh BUILD_DIR lost-peer  a killed agent still stops the secure team, naming it
# Needs root (unshare -n), openssl and python3 (exit 77 without).
set -euo pipefail
build=$(cd "${1:?usage: security_test.sh BUILD_DIR run|intruders|lost-peer}" && pwd)
what=${2:?usage: security_test.sh BUILD_DIR run|intruders|lost-peer}
src=$(cd "$(dirname "$0")/../.." && pwd)
say() { printf '[security-test %s] %s\n' "$(date +%T)" "$*"; }
fail() { say "FAILED: $*"; exit 1; }
if [ "$(id -u)" -ne 0 ] || ! command -v openssl > /dev/null || ! command -v python3 > /dev/null; then
  say "skipped: needs root (unshare -n), openssl and python3"
  exit 77
fi
if [ -z "${COOP_IN_NETNS:-}" ]; then  # again, inside a network namespace of its own with only lo
  exec unshare -n env COOP_IN_NETNS=1 "$0" "$@"
fi
ip link set lo up
work=$(mktemp -d /tmp/coop-security-test-XXXXXX)
trap 'rm -rf "$work"' EXIT
coop=$build/bin/coop
scenario=$src/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml
pki=$work/pki
"$src/deploy/security/make-pki.sh" "$pki" 1 2 > "$work/pki.log" || { cat "$work/pki.log"; fail "make-pki.sh"; }

# the task's numbers of two runs' summaries are equal (not the wall-clock times)
same_numbers() {
  python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
timing = {"wall_time_s", "solve_time_ms", "cycle_time_ms", "peak_memory_mb"}
diff = [k for k in a if k not in timing and a[k] != b.get(k)]
if diff:
    print("[security-test] differ: " + ", ".join("%s %s vs %s" % (k, a[k], b.get(k)) for k in diff))
    sys.exit(1)
print("[security-test] the same numbers: converged %s at %s s, %d steps, %s dropped samples; wall %.2f vs %.2f s, cycle median %.2f vs %.2f ms"
      % (a["converged"], a["converged_at_s"], a["steps"], a["dropped_samples"], a["wall_time_s"], b["wall_time_s"],
         a["cycle_time_ms"]["median"], b["cycle_time_ms"]["median"]))
PY
}

# counts the frames on lo that carry MARKER while COMMAND runs (AF_PACKET, this namespace only)
sniff() {
  local marker=$1; shift
  python3 "$src/tests/deploy/sniff.py" lo "$marker" "$work/sniff.count" &
  local sniffer=$!
  while [ ! -f "$work/sniff.count.ready" ]; do sleep 0.05; done
  "$@" || true
  touch "$work/sniff.count.stop"
  wait $sniffer
  rm -f "$work/sniff.count.ready" "$work/sniff.count.stop"
}

plain_run() {
  "$coop" run "$scenario" --quiet --no-report --domain 180 --out "$work/plain" > "$work/plain.log" 2>&1 || { cat "$work/plain.log"; fail "the plain run"; }
}

case "$what" in
  run)
    # the marker: the recorder's READY status says "every stream matched" (user data only; the names of the
    # participants and topics travel in clear in the handshake, as the spec has it)
    marker="every stream matched"
    sniff "$marker" plain_run
    read -r frames plain_hits < "$work/sniff.count"
    say "plain: $frames frames on lo, $plain_hits carry '$marker'"
    [ "$plain_hits" -gt 0 ] || fail "the probe saw no plaintext in the plain run: it does not work"
    secure_run() { "$coop" run "$scenario" --quiet --no-report --domain 181 --security-dir "$pki" --out "$work/secure" > "$work/secure.log" 2>&1; }
    sniff "$marker" secure_run
    read -r frames secure_hits < "$work/sniff.count"
    say "secure: $frames frames on lo, $secure_hits carry '$marker'"
    [ -f "$work/secure/summary.json" ] || { cat "$work/secure.log"; fail "the secure run wrote no summary"; }
    same_numbers "$work/secure/summary.json" "$work/plain/summary.json" || fail "the secure run's numbers are not the plain run's"
    [ "$secure_hits" -eq 0 ] || fail "$secure_hits frames of the secure run carry '$marker' in clear"
    # --secure makes a PKI of the run's own
    "$coop" run "$scenario" --quiet --no-report --domain 182 --secure --out "$work/fresh" > "$work/fresh.log" 2>&1 || { cat "$work/fresh.log"; fail "coop run --secure"; }
    [ -f "$work/fresh/security/sim.permissions.p7s" ] || fail "coop run --secure made no PKI in OUT/security"
    same_numbers "$work/fresh/summary.json" "$work/plain/summary.json" || fail "coop run --secure's numbers are not the plain run's" ;;
  intruders)
    plain_run
    # the intruders' credentials: another CA's identity; a real identity without the grant on commands (mocap);
    # permissions signed by a CA of its own (forged); permissions that expired
    rogue=$work/rogue
    "$src/deploy/security/make-pki.sh" "$rogue" 1 > /dev/null
    forged=$work/forged
    cp -r "$pki" "$forged"
    sed 's/<topic>coop_Rearm<\/topic>/<topic>coop_Rearm<\/topic><topic>coop_AgentCommand<\/topic>/' "$pki/coop.permissions.xml" > "$forged/coop.permissions.xml"
    openssl ecparam -name prime256v1 -genkey -noout -out "$work/forger.key"
    openssl req -x509 -new -key "$work/forger.key" -sha256 -days 30 -subj "/O=coop/CN=coop permissions_ca" -out "$work/forger.pem" 2> /dev/null
    openssl smime -sign -in "$forged/coop.permissions.xml" -text -out "$forged/coop.permissions.p7s" -signer "$work/forger.pem" -inkey "$work/forger.key"
    expired=$work/expired
    cp -r "$pki" "$expired"
    sed -E 's|<not_after>[^<]*</not_after>|<not_after>2020-01-02T00:00:00</not_after>|; s|<not_before>[^<]*</not_before>|<not_before>2020-01-01T00:00:00</not_before>|' \
      "$pki/agent-1.permissions.xml" > "$expired/agent-1.permissions.xml"
    openssl smime -sign -in "$expired/agent-1.permissions.xml" -text -out "$expired/agent-1.permissions.p7s" -signer "$pki/permissions_ca.pem" -inkey "$pki/permissions_ca.key"
    n=0
    for case in "none|" "other CA|$rogue agent-1" "no grant|$pki mocap" "forged permissions|$forged coop" "expired permissions|$expired agent-1"; do
      name=${case%%|*}
      creds=${case#*|}
      n=$((n + 1))
      domain=$((182 + n))
      out=$work/run-$n
      "$coop" run "$scenario" --quiet --no-report --domain $domain --security-dir "$pki" --out "$out" > "$work/run-$n.log" 2>&1 &
      team=$!
      sleep 0.3
      # shellcheck disable=SC2086
      rc=0; timeout 20 "$build/tests/coop_intruder" $domain 3 1 6 3 $creds > "$work/intruder-$n.log" 2>&1 || rc=$?
      wait $team || { cat "$work/run-$n.log"; fail "$name: the secure run failed with the intruder about"; }
      intruder=$(tail -1 "$work/intruder-$n.log")
      say "$name: the intruder: $intruder (exit $rc)"
      same_numbers "$out/summary.json" "$work/plain/summary.json" || fail "$name: the run is not the plain run: a sample reached it"
      # the refusal: who refused, and Cyclone's reason
      case "$name" in
        none) expect="matched at most 0 readers"; where=$work/intruder-$n.log ;;
        "other CA") expect="handshake reply failed: Certificate not valid"; where="$out/logs/*.log" ;;
        "no grant") expect="refused: DDS create topic coop_AgentCommand: Not Allowed By Security"; where=$work/intruder-$n.log ;;
        "forged permissions") expect="Failed to parse PKCS7 SMIME document.*self-signed certificate"; where=$work/intruder-$n.log ;;
        "expired permissions") expect="Permissions validity period expired"; where=$work/intruder-$n.log ;;
      esac
      # shellcheck disable=SC2086
      line=$(grep -h -m1 -E "$expect" $where 2> /dev/null || true)
      [ -n "$line" ] || { cat "$work/intruder-$n.log"; fail "$name: no '$expect' in $where"; }
      echo "$intruder" | grep -q "matched at most 0 readers" || [ "$rc" -eq 3 ] || fail "$name: the intruder's writers matched a reader"
      say "  refused: ${line:0:200}"
    done ;;
  lost-peer)
    # the participants on their own (no coop parent to notice a child's death): the peers must see it by the
    # liveliness of the encrypted status writers
    sed 's/^  clock: lockstep/  clock: realtime/' "$scenario" > "$work/realtime.yaml"
    grep -q "clock: realtime" "$work/realtime.yaml" || fail "no clock to set in $scenario"
    export CYCLONEDDS_URI=file://$src/deploy/cyclonedds/loopback.xml
    common=(--scenario "$work/realtime.yaml" --domain 190 --security-dir "$pki" --start-timeout 20)
    "$build/bin/coop-sim" "${common[@]}" --without-recorder > "$work/sim.log" 2>&1 &
    sim=$!
    "$build/bin/coop-agent" "${common[@]}" --agent 1 > "$work/agent-1.log" 2>&1 &
    agent1=$!
    "$build/bin/coop-agent" "${common[@]}" --agent 2 > "$work/agent-2.log" 2>&1 &
    agent2=$!
    for _ in $(seq 200); do grep -q "coop-sim: running" "$work/sim.log" && break; sleep 0.05; done
    grep -q "coop-sim: running" "$work/sim.log" || { kill -9 $sim $agent1 $agent2 2> /dev/null; cat "$work"/*.log; fail "the secure team did not start"; }
    sleep 1
    kill -9 $agent1
    killed=$(date +%s.%N)
    codes=
    for p in $sim $agent2; do
      rc=0; timeout 10 tail --pid=$p -f /dev/null || kill -9 $p 2> /dev/null || true
      wait $p || rc=$?
      codes="$codes $rc"
    done
    wait $agent1 2> /dev/null || true
    [ "$codes" = " 3 3" ] || { cat "$work/sim.log" "$work/agent-2.log"; fail "the sim and agent 2 exited$codes, not 3 and 3"; }
    for who in sim agent-2; do
      grep -q "lost participant agent-1" "$work/$who.log" || { cat "$work/$who.log"; fail "$who did not name agent-1 lost"; }
    done
    stopped=$(python3 - "$work/sim.log" "$killed" <<'PY'
import datetime, re, sys
for line in open(sys.argv[1]):
    if "lost participant agent-1" in line:
        t = datetime.datetime.strptime(re.match(r"\[([^\]]+)\]", line).group(1), "%Y-%m-%d %H:%M:%S.%f")
        print("%.2f" % (t.replace(tzinfo=datetime.timezone.utc).timestamp() - float(sys.argv[2])))
        break
PY
)
    say "agent 1 killed: the sim named it lost ${stopped} s later; the sim and agent 2 exited 3"
    python3 -c "import sys; sys.exit(0 if float('$stopped') <= 0.3 else 1)" || fail "the stop took ${stopped} s, more than 3 periods" ;;
  *) fail "unknown case $what" ;;
esac
say "passed: $what"
