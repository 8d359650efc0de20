#!/usr/bin/env python3
"""Did Fast DDS read what coop sent? Compares, for each run NAME, what coop echo heard (NAME.cyclone.jsonl, each
sample checked as the participants check it) with what the Fast DDS peer heard (NAME.fastdds.jsonl).

  same_samples.py CYCLES NAME[:FROM]...
  same_samples.py --ros2 CYCLES NAME[:FROM]...   the same against coop-ros2-mirror's topics (NAME.ros2.jsonl, ROS 2
                                                names, keyless: one instance per topic), the mirrored topics only

Per run: every sample coop echo heard is valid; every topic it heard, Fast DDS heard; the samples of cycles
FROM..FROM+CYCLES-1 (FROM: 0 unless given) are the same on both sides, field for field and as many (a multiset); Missions and Stops all the
same; each participant's last status the same (but the recorder's); one Fast DDS instance per key and a key per instance. Some run's
ObjectPlans are larger than a fragment (Cyclone's 1344 bytes), so they crossed fragmented."""
import collections
import json
import sys

KEYS = {"coop_AgentState": "agent_id", "coop_TrueState": "agent_id", "coop_AgentCommand": "agent_id",
        "coop_ObjectPlan": "agent_id", "coop_ActuatorStatus": "agent_id", "coop_ParticipantStatus": "name"}
CYCLE = {"coop_ActuatorStatus": "state_cycle"}  # the cycle field, where it is not "cycle"
WHOLE = {"coop_Mission", "coop_Stop", "coop_Rearm"}  # compared whole, whatever their cycle
FRAGMENT_BYTES = 1344


def load(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def canon(sample):
    return json.dumps(sample, sort_keys=True)


ROS2 = {"rt/coop/agent_state": "coop_AgentState", "rt/coop/true_state": "coop_TrueState",
        "rt/coop/agent_command": "coop_AgentCommand", "rt/coop/object_plan": "coop_ObjectPlan",
        "rt/coop/participant_status": "coop_ParticipantStatus", "rt/coop/stop": "coop_Stop",
        "rt/coop/actuator_status": "coop_ActuatorStatus"}


def check(name, first, cycles, ros2=False):
    cyc, fast = load(name + ".cyclone.jsonl"), load(name + (".ros2.jsonl" if ros2 else ".fastdds.jsonl"))
    if ros2:
        cyc = [l for l in cyc if l["topic"] in ROS2.values()]
        for l in fast:
            l["topic"] = ROS2[l["topic"]]
    problems = []
    dropped = [l for l in cyc if "valid" not in l]
    if dropped:
        problems.append("coop echo dropped %d samples, e.g. %s" % (len(dropped), dropped[0].get("dropped")))
    by_topic = lambda lines: collections.defaultdict(list, {t: [l["sample"] for l in lines if l["topic"] == t]
                                                            for t in {l["topic"] for l in lines}})
    c, f = by_topic(cyc), by_topic(fast)
    report = []
    for topic in sorted(c):
        if not f[topic]:
            problems.append("%s: Fast DDS heard none of coop's %d samples" % (topic, len(c[topic])))
            continue
        if topic == "coop_ParticipantStatus":
            last = lambda samples: {s["name"]: canon(s) for s in samples}
            lc, lf = last(c[topic]), last(f[topic])
            # not the recorder's: in a heard run it joins last (the sim's start waits for it) and may end with
            # the run before Fast DDS matched its status writer
            for who in sorted((set(lc) | set(lf)) - {"coop"}):
                if lc.get(who) != lf.get(who):
                    problems.append("%s: the last status of %s: coop echo %s, Fast DDS %s" % (topic, who, lc.get(who), lf.get(who)))
            report.append("%s: last of %d participants" % (topic, len(lc)))
            continue
        field = CYCLE.get(topic, "cycle")
        if topic in WHOLE:
            early = lambda samples: collections.Counter(canon(s) for s in samples)
        else:
            early = lambda samples: collections.Counter(canon(s) for s in samples if first <= s[field] < first + cycles)
        ec, ef = early(c[topic]), early(f[topic])
        if ec != ef:
            missing, extra = ec - ef, ef - ec
            problems.append("%s: cycles %d..%d differ: %d samples coop sent that Fast DDS did not read (e.g. %s), %d it read "
                            "that coop echo did not" % (topic, first, first + cycles - 1, sum(missing.values()), list(missing)[:1][0][:160]
                                                        if missing else "-", sum(extra.values())))
        report.append("%s: %d samples equal (%d in all)" % (topic, sum(ec.values()), len(c[topic])))
    for topic in ROS2.values() if ros2 else []:
        handles = {l["instance"] for l in fast if l["topic"] == topic}
        if len(handles) > 1:
            problems.append("%s: the keyless mirror has %d instances" % (topic, len(handles)))
    for topic, key in KEYS.items() if not ros2 else []:
        instances = collections.defaultdict(set)
        for l in fast:
            if l["topic"] == topic:
                instances[l["sample"][key]].add(l["instance"])
        if any(len(v) != 1 for v in instances.values()):
            problems.append("%s: a key with several instances: %s" % (topic, dict(instances)))
        handles = [h for v in instances.values() for h in v]
        if len(handles) != len(set(handles)):
            problems.append("%s: one instance for several keys: %s" % (topic, dict(instances)))
    largest = max([8 * (len(p["object_poses"]) + len(p["object_velocities"]) + len(p["base_poses"])) for p in c["coop_ObjectPlan"]] + [0])
    report.append("ObjectPlans of up to %d bytes of values" % largest)
    print("[same-samples] %s: %s" % (name, "; ".join(report)))
    for p in problems:
        print("[same-samples] %s: %s" % (name, p))
    return not problems, largest


if __name__ == "__main__":
    args = sys.argv[1:]
    ros2 = args[0] == "--ros2"
    if ros2:
        args = args[1:]
    n = int(args[0])
    runs = [(a.split(":") + ["0"])[:2] for a in args[1:]]
    results = [check(name, int(first), n, ros2) for name, first in runs]
    largest = max(r[1] for r in results)
    if largest <= FRAGMENT_BYTES:
        print("[same-samples] no ObjectPlan was larger than a fragment (%d bytes): none crossed fragmented" % FRAGMENT_BYTES)
    sys.exit(0 if all(r[0] for r in results) and largest > FRAGMENT_BYTES else 1)
