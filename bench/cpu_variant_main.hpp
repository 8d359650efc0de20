#pragma once
// The solver's benchmarks run as the programs do: the CPU's build of the solver (COOP_CPU_VARIANT=baseline:
// the baseline's), named in the benchmark's context as coop_cpu_variant (docs/deploy.md, "CPU variants").
#include <benchmark/benchmark.h>

#include "coop/service/cpu_variant.hpp"

inline int run_benchmarks_on_this_cpus_build(int argc, char** argv) {
  coop::service::exec_cpu_variant(argv);
  benchmark::AddCustomContext("coop_cpu_variant", coop::service::cpu_variant());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
