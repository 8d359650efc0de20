#!/usr/bin/env python3
"""Two builds of one benchmark, run in turns in one session: each counter's median over the rounds per build
and their ratio (base / new: > 1 is faster). Turns, not one build after the other, so that a machine's drift
(another job, the clock's governor) falls on both alike.

  bench/interleave.py BASE/bench/bench_ocp NEW/bench/bench_ocp --filter RtiSplit [--rounds 3] [--counters a,b]
"""
import argparse
import json
import statistics
import subprocess
import sys


def run(binary, filter_, min_time):
    cmd = [binary, f"--benchmark_filter={filter_}", "--benchmark_format=json"]
    if min_time:
        cmd.append(f"--benchmark_min_time={min_time}")
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    return {b["name"]: b for b in json.loads(out)["benchmarks"]}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("base")
    parser.add_argument("new")
    parser.add_argument("--filter", required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--counters", default="", help="comma-separated (default: every counter, else real_time)")
    parser.add_argument("--min-time", default="", help="google benchmark's --benchmark_min_time")
    args = parser.parse_args()
    samples = {"base": {}, "new": {}}
    for _ in range(args.rounds):
        for which, binary in (("base", args.base), ("new", args.new)):
            for name, b in run(binary, args.filter, args.min_time).items():
                for key, value in b.items():
                    if isinstance(value, (int, float)) and key not in ("iterations", "repetitions", "repetition_index",
                                                                         "threads", "family_index",
                                                                         "per_family_instance_index"):
                        samples[which].setdefault((name, key), []).append(value)
    wanted = [c for c in args.counters.split(",") if c]
    print(f"{'benchmark':45s} {'counter':22s} {'base':>11s} {'new':>11s} {'base/new':>8s}")
    for (name, key), base in samples["base"].items():
        if (wanted and key not in wanted) or (not wanted and key in ("cpu_time",)):
            continue
        new = samples["new"].get((name, key))
        if not new:
            continue
        b, n = statistics.median(base), statistics.median(new)
        ratio = f"{b / n:8.2f}" if n else "       -"
        print(f"{name:45s} {key:22s} {b:11.4g} {n:11.4g} {ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
