// Closed-loop cost of the Ipopt-based kinematic controllers: a full run of a thesis scenario per benchmark
// iteration, reporting per-step solve time (median, p90, max) and Ipopt iterations per step as counters.
// Run: build/bench/bench_ocp --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <algorithm>

#include "coop/run/recorder.hpp"
#include "coop/sim/inproc_run.hpp"

namespace {

void closed_loop(benchmark::State& state, const char* file) {
  auto sc = coop::scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/" + file);
  sc.horizon = static_cast<int>(state.range(0));
  std::vector<double> step_ms, iterations;
  bool converged = true;
  for (auto _ : state) {
    coop::run::Recorder recorder(sc);
    const auto result = coop::sim::run_inproc(sc, recorder);
    converged = converged && result.summary.converged;
    for (const auto& step : recorder.steps()) {
      if (step.solves.empty()) continue;
      double ms = 0.0;  // a DNMPC step is the chain of every agent's solve; a CNMPC step is one solve
      int its = 0;
      for (const auto& s : step.solves) {
        ms += s.solve_time_ms;
        its = std::max(its, s.iterations);
      }
      step_ms.push_back(ms);
      iterations.push_back(its);
    }
  }
  const auto t = coop::run::stats_of(step_ms);
  const auto it = coop::run::stats_of(iterations);
  state.counters["step_ms_median"] = t.median;
  state.counters["step_ms_p90"] = t.p90;
  state.counters["step_ms_max"] = t.max;
  state.counters["iterations_median"] = it.median;
  state.counters["iterations_max"] = it.max;
  state.counters["converged"] = converged ? 1 : 0;
}

void BM_Cnmpc521(benchmark::State& state) { closed_loop(state, "thesis-5.2.1-kinematic-cnmpc.yaml"); }
void BM_Dnmpc522(benchmark::State& state) { closed_loop(state, "thesis-5.2.2-kinematic-dnmpc.yaml"); }
BENCHMARK(BM_Cnmpc521)->Arg(3)->Arg(10)->Arg(20)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_Dnmpc522)->Arg(3)->Arg(10)->Arg(20)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
