#!/usr/bin/env bash
# Runs each libFuzzer target for a bounded time on its corpus (not in ctest: minutes, not seconds).
#   tests/fuzz/run.sh [SECONDS_PER_TARGET] [TARGET...]       (default 60 s; targets: scenario robot_config
#                                                             sample_checker drivers)
# Builds build-fuzz/ with clang (-DCOOP_FUZZ=ON: ASan + UBSan + coverage), seeds each target with
# tests/fuzz/corpus/<target>/ (kept in the repository; COOP_FUZZ_UPDATE_CORPUS=1 merges what a run found that
# adds coverage into it), writes new inputs to build-fuzz/corpus/<target>/ and any crash, leak or hang to
# build-fuzz/findings/. Prints per target the executions, the coverage and the findings; exit 1 on a finding.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scenario robot_config sample_checker drivers)
build=$src/build-fuzz
command -v clang++-14 > /dev/null || { echo "run.sh: needs clang-14 (deploy/setup.sh installs it)" >&2; exit 2; }
if [ ! -f "$build/CMakeCache.txt" ]; then
  mkdir -p "$build"
  CC=clang-14 CXX=clang++-14 cmake -S "$src" -B "$build" -DCOOP_FUZZ=ON -DCOOP_BUILD_TESTS=OFF -DCOOP_BUILD_BENCH=OFF \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 2; }
fi
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}" > "$build/build.log" 2>&1 || { tail -30 "$build/build.log"; exit 2; }
mkdir -p "$build/findings"
found=0
for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t" "$src/tests/fuzz/corpus/$t"
  log=$build/fuzz_$t.log
  rc=0
  "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$build/findings/$t-" "$build/corpus/$t" "$src/tests/fuzz/corpus/$t" > "$log" 2>&1 || rc=$?
  runs=$(awk '/stat::number_of_executed_units/ {print $2}' "$log")
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 || true)
  if [ $rc -ne 0 ]; then
    found=1
    echo "fuzz_$t: FINDING after ${runs:-?} executions: $(grep -m1 -E 'ERROR|runtime error|deadly signal|timeout' "$log" || true)"
    echo "  the input: $(ls -t "$build/findings/$t-"* 2> /dev/null | head -1); the log: $log"
  else
    echo "fuzz_$t: ${runs:-?} executions in ${seconds} s, ${cov:-cov: ?} edges, no finding"
  fi
  if [ "${COOP_FUZZ_UPDATE_CORPUS:-0}" = 1 ]; then
    "$build/tests/fuzz/fuzz_$t" -merge=1 "$src/tests/fuzz/corpus/$t" "$build/corpus/$t" > /dev/null 2>&1 || true
  fi
done
exit $found
