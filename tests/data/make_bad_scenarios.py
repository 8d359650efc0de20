#!/usr/bin/env python3
"""Writes tests/data/bad/*: scenario files that must be refused, each derived from the shipped thesis 5.2.2
scenario by one edit, and bad/expected.tsv: file <TAB> the key path (or message part) the error must name.
Run it again after changing the scenario format; the tests read only the files it writes."""
import pathlib

here = pathlib.Path(__file__).resolve().parent
base = (here.parent.parent / "scenarios" / "thesis-5.2.2-kinematic-dnmpc.yaml").read_text()
cnmpc_base = (here.parent.parent / "scenarios" / "thesis-5.2.1-kinematic-cnmpc.yaml").read_text()
out = here / "bad"
out.mkdir(exist_ok=True)
for old in out.glob("*"):
    old.unlink()

def edit(text, old, new, count=1):
    assert old in text, old
    return text.replace(old, new, count)

cases = []
def case(name, content, key):
    cases.append((name, key))
    mode = "wb" if isinstance(content, bytes) else "w"
    with open(out / name, mode) as f:
        f.write(content)

case("missing-name.yaml", edit(base, "name: thesis-5.2.2-kinematic-dnmpc\n", ""), "name: missing required key")
case("unknown-top-key.yaml", base + "colour: red\n", "colour: unknown key")
case("horizon-not-a-number.yaml", edit(base, "horizon: 3", "horizon: three"), "horizon")
case("horizon-fractional.yaml", edit(base, "horizon: 3", "horizon: 2.5"), "horizon")
case("negative-sampling-time.yaml", edit(base, "sampling_time: 0.1", "sampling_time: -0.1"), "sampling_time: must be > 0")
case("quoted-number.yaml", edit(base, "sampling_time: 0.1", 'sampling_time: "0.1"'), "sampling_time")
case("duration-overflow.yaml", edit(base, "duration: 20.0", "duration: 1e999"), "duration")
case("model-unknown.yaml", edit(base, "model: kinematic", "model: elastic"), "model: must be one of")
case("scheme-missing.yaml", edit(base, "scheme: dnmpc\n", ""), "scheme: missing required key")
case("grasp-offset-wrong-length.yaml", edit(base, "grasp_offset: [0, 0, 0.065]", "grasp_offset: [0, 0.065]"),
     "agents[0].grasp_offset: expected 3 entries")
case("initial-nan.yaml", edit(base, "initial: [0, 0,", "initial: [.nan, 0,"), "agents[0].initial[0]: NaN")
case("initial-infinite.yaml", edit(base, "initial: [0, 0,", "initial: [.inf, 0,"), "agents[0].initial[0]: must be finite")
case("state-min-above-max.yaml", edit(base, "state_min: [-.inf, -.inf, -6.2831853072", "state_min: [-.inf, -.inf, 7.0"),
     "agents[0].state_min[2]")
case("initial-outside-bounds.yaml", edit(base, "initial: [0, 0, 0, 0, 0.7853981634,", "initial: [0, 0, 0, 0, 0.01,"),
     "agents[0].initial[4]")
case("initial-inside-obstacle.yaml", edit(base, "center: [0.3, -0.28126, 0.35]", "center: [0.02, -0.28126, 0.26]"),
     "agents[0].initial: the object's bounding sphere starts inside obstacles[0]")
case("initial-poses-disagree.yaml", edit(base, "initial: [0, -0.56252,", "initial: [0, -0.6,"), "agents[1].initial")
case("goal-poses-disagree.yaml", edit(base, "goal:    [1.0, -0.56252,", "goal:    [1.2, -0.56252,"), "agents[1].goal")
case("duplicate-id.yaml", edit(base, "  - id: 2", "  - id: 1"), "agents[1].id: duplicate agent id 1")
case("duplicate-priority.yaml", edit(base, "    priority: 2", "    priority: 1"), "agents[1].priority: duplicate")
case("priority-not-a-permutation.yaml", edit(base, "    priority: 2", "    priority: 3"), "agents[1].priority")
case("weights-wrong-length.yaml", edit(base, "Q: [100, 100, 1, 1, 1, 1]", "Q: [100, 100, 1, 1, 1]"), "agents[0].Q")
case("negative-weight.yaml", edit(base, "R: [100, 100, 1, 10, 10, 10]", "R: [100, -100, 1, 10, 10, 10]"), "agents[0].R[1]")
case("unknown-agent-key.yaml", edit(base, "    priority: 1\n", "    priority: 1\n    colour: red\n"), "agents[0].colour: unknown key")
case("negative-link.yaml", edit(base, "links: [0.1513, 0.1432, 0.115]", "links: [0.1513, -0.1432, 0.115]"), "agents[0].links[1]")
case("no-links.yaml", edit(base, "links: [0.1513, 0.1432, 0.115]", "links: []"), "agents[0].links")
case("pitched-grasp.yaml", edit(base, "grasp_rotation: [0, 0, 0]", "grasp_rotation: [0, 0.3, 0]"), "agents[0].grasp_rotation")
case("obstacle-radius-and-axes.yaml", edit(base, "radius: 0.07071}", "radius: 0.07071, semi_axes: [0.1, 0.1, 0.1]}"),
     "obstacles[0]: give exactly one of")
case("obstacle-negative-radius.yaml", edit(base, "radius: 0.07071}", "radius: -0.07071}"), "obstacles[0].radius")
case("missing-coupling-tolerance.yaml", "".join(l for l in base.splitlines(True) if not l.startswith("coupling_tolerance:")),
     "coupling_tolerance: missing")
case("cnmpc-section-with-dnmpc.yaml", base + "cnmpc: {}\n", "cnmpc: only allowed with scheme: cnmpc")
case("tolerance-missing-angle.yaml", edit(base, "goal_tolerance: {position: 0.01, angle: 0.03}", "goal_tolerance: {position: 0.01}"),
     "goal_tolerance.angle: missing required key")
case("clock-unknown.yaml", edit(base, "clock: lockstep", "clock: wallclock"), "simulation.clock")
case("agents-empty.yaml", base[:base.index("agents:")] + "agents: []\n" + base[base.index("obstacles:"):], "agents: expected a list")
case("cnmpc-missing-section.yaml", cnmpc_base[:cnmpc_base.index("cnmpc:\n")] + cnmpc_base[cnmpc_base.index("simulation:"):],
     "cnmpc: missing required key")
case("cnmpc-q-wrong-length.yaml", edit(cnmpc_base, "Q: [100, 100, 100, 1, 1,  ", "Q: [100, 100, 1, 1,  "), "cnmpc.Q: expected 17 entries")
case("cnmpc-goal-disagrees.yaml", edit(cnmpc_base, "object_goal: [1.0,", "object_goal: [1.5,"), "cnmpc.object_goal")
case("cnmpc-input-min-above-max.yaml", edit(cnmpc_base, "input_min: [-0.2,", "input_min: [0.3,"), "cnmpc.input_min[0]")
case("agent-weights-with-cnmpc.yaml", edit(cnmpc_base, "    priority: 1\n", "    priority: 1\n    Q: [1, 1, 1, 1, 1, 1]\n"),
     "agents[0].Q: unknown key")
# whole-file problems: the message names what is wrong
case("malformed.yaml", edit(base, "links: [0.1513, 0.1432, 0.115]", "links: [0.1513, 0.1432, 0.115"), "malformed YAML")
case("empty.yaml", "", "empty file")
case("only-comments.yaml", "# nothing here\n", "empty file")
case("binary.yaml", bytes(range(256)) * 4, "not a text file")
case("invalid-utf8.yaml", base.encode() + b"# \xc3\x28\n", "not a text file: invalid UTF-8")
case("absurd-flow-nesting.yaml", "name: " + "[" * 100000 + "]" * 100000 + "\n", "nesting too deep")
case("absurd-block-nesting.yaml", "name:\n" + "".join(" " * i + "- \n" for i in range(1, 400)), "nesting too deep")
case("absurd-compact-nesting.yaml", "agents:\n" + "- " * 50000 + "x\n", "nesting too deep")
case("terminal-cost-unknown.yaml", base + "controller:\n  terminal_cost: lqr\n", "controller.terminal_cost: must be one of")
case("terminal-cost-riccati-zero-input-weight.yaml",
     edit(base, "R: [100, 100, 1, 10, 10, 10]", "R: [100, 100, 0, 10, 10, 10]") + "controller:\n  terminal_cost: riccati\n",
     "controller.terminal_cost: riccati needs every R entry > 0, agents[0].R")
case("measurement-delay-not-whole-periods.yaml", base + "controller:\n  measurement_delay: 0.15\n",
     "controller.measurement_delay: 0.15 s is not a whole number of sampling periods")
case("follower-rate-share-above-one.yaml", base + "controller:\n  follower_rate_share: 1.5\n",
     "controller.follower_rate_share: 1.5 would ask more than a follower's rate bounds")
case("follower-rate-share-negative.yaml", base + "controller:\n  follower_rate_share: -0.5\n", "controller.follower_rate_share")
case("follower-rate-share-with-cnmpc.yaml", cnmpc_base + "controller:\n  follower_rate_share: 0.8\n",
     "controller.follower_rate_share: is for the kinematic DNMPC")
case("estimator-unknown-key.yaml", base + "controller:\n  estimator: {gain: 0.5}\n", "controller.estimator.gain: unknown key")
case("estimator-negative-noise.yaml", base + "controller:\n  estimator: {process_std: {position: -0.001, angle: 0.001}}\n",
     "controller.estimator.process_std.position")
case("two-documents.yaml", base + "---\n" + base, "more than one YAML document")
case("not-a-mapping.yaml", "- 1\n- 2\n", "expected a mapping")

with open(out / "expected.tsv", "w") as f:
    for name, key in cases:
        f.write(f"{name}\t{key}\n")
print(f"{len(cases)} bad scenario files in {out}")
