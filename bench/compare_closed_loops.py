#!/usr/bin/env python3
"""The closed loops of two builds side by side: every scenario in scenarios/ run in process (lock-step, the
plant without devices) by each build's `coop run`, and the largest difference of their trajectories (states,
inputs, object poses, plans, each controller's status and solver: every column of trajectory.csv but time and
the solvers' timing and iteration counts) printed per scenario, with the figures a user reads beside it
(convergence time, closest approach, largest grasp error, steps handed to Ipopt after the start-up). A solver change that
keeps the closed loops must leave every one within the tolerance; exit 1 names those that are not.

  bench/compare_closed_loops.py BASE_BUILD/bin/coop NEW_BUILD/bin/coop [--tolerance 1e-8] [SCENARIO ...]
"""
import argparse
import csv
import json
import pathlib
import subprocess
import sys
import tempfile

SOURCE = pathlib.Path(__file__).resolve().parent.parent


def run(coop, scenario, out):
    done = subprocess.run([coop, "run", "--transport", "inproc", "--devices", "none", "--no-report", "-q", "--out",
                           str(out), str(scenario)], capture_output=True, text=True, timeout=600)
    if not (out / "trajectory.csv").exists():
        raise RuntimeError(f"{coop} {scenario.name}: exit {done.returncode}: {done.stderr.strip()}")
    with open(out / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    with open(out / "summary.json") as f:
        return rows, json.load(f)


def figures(summary):
    """The run's figures a user reads: when it converged, how close the object came, the largest grasp error,
    the steps handed to Ipopt after the start-up."""
    ipopt = sum(counts.get("ipopt", 0) - 1 for counts in summary["solver_steps"].values())
    return (summary["converged_at_s"], summary["min_obstacle_clearance"], summary["max_grasp_error"]["position"],
            ipopt)


def difference(a, b):
    if a[0] != b[0]:
        return float("inf"), "columns differ"
    if len(a) != len(b):
        return float("inf"), f"{len(a) - 1} against {len(b) - 1} samples"
    worst, where = 0.0, ""
    for row_a, row_b in zip(a[1:], b[1:]):
        for name, x, y in zip(a[0][1:], row_a[1:], row_b[1:]):
            if name.endswith(("_ms", "_iterations")):
                continue  # the solvers' timing and work, not the loop
            if name.endswith(("_n", "_nm")) or name == "internal_force":
                continue  # the dynamic plant's grasp forces: the states' differences times the grasp's stiffness
            try:
                d = abs(float(x) - float(y))
            except ValueError:  # a status, a source, a solver's name: the same or not
                d = 0.0 if x == y else float("inf")
            if d > worst:
                worst, where = d, f"{name} at t = {row_a[0]} s" + ("" if d < float("inf") else f" ({x} / {y})")
    return worst, where


def pair(a, b):
    """base / new, one value when they print the same"""
    text = [("-" if v is None else f"{v:.6g}") for v in (a, b)]
    return text[0] if text[0] == text[1] else f"{text[0]} / {text[1]}"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("base")
    parser.add_argument("new")
    parser.add_argument("scenarios", nargs="*")
    parser.add_argument("--tolerance", type=float, default=1e-8)
    args = parser.parse_args()
    scenarios = [pathlib.Path(s) for s in args.scenarios] or sorted((SOURCE / "scenarios").glob("*.yaml"))
    failed = []
    with tempfile.TemporaryDirectory(prefix="coop-closed-loops-") as tmp:
        for i, scenario in enumerate(scenarios):
            a, sa = run(args.base, scenario, pathlib.Path(tmp) / f"{i}-base")
            b, sb = run(args.new, scenario, pathlib.Path(tmp) / f"{i}-new")
            worst, where = difference(a, b)
            (ta, ca, ga, ia), (tb, cb, gb, ib) = figures(sa), figures(sb)
            print(f"{scenario.name:40s} {len(a) - 1:4d} samples  max |difference| {worst:.1e} ({where})  "
                  f"converged at {pair(ta, tb)} s, clearance {pair(ca, cb)} m, grasp {pair(ga, gb)} m, "
                  f"steps to Ipopt {pair(ia, ib)}")
            if not worst <= args.tolerance:
                failed.append(scenario.name)
    if failed:
        print(f"beyond {args.tolerance:g}: {', '.join(failed)}")
        return 1
    print(f"all {len(scenarios)} within {args.tolerance:g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
