// Closed-loop cost of the controllers per solver: a full in-process run of a scenario per benchmark iteration
// (the kinematic runs 200 steps, the dynamic ones 400 on the full closed chain), reporting the per-step solve time as counters: step_ms_* (a DNMPC step is the chain
// of every agent's solve, a CNMPC step its one solve), agent_ms_median (one DNMPC agent's solve), and the
// iterations per solve. Arguments: solver (0 ipopt, 1 sqp, 2 rti), horizon. One thread.
// Run: build/bench/bench_ocp --benchmark_counters_tabular=true   (docs/ocp.md has the table)
#include <benchmark/benchmark.h>

#include "cpu_variant_main.hpp"

#include <algorithm>
#include <chrono>
#include <optional>

#include "coop/control/team_controller.hpp"
#include "coop/run/recorder.hpp"
#include "coop/sim/inproc_run.hpp"

namespace {

constexpr coop::ocp::SolverKind kSolvers[] = {coop::ocp::SolverKind::ipopt, coop::ocp::SolverKind::sqp,
                                              coop::ocp::SolverKind::rti};

void closed_loop(benchmark::State& state, const char* file, std::optional<bool> rk4 = std::nullopt) {
  auto sc = coop::scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/" + file);
  if (rk4) sc.controller.rk4 = rk4;
  sc.controller.solver = kSolvers[state.range(0)];
  sc.horizon = static_cast<int>(state.range(1));
  state.SetLabel(coop::ocp::to_string(sc.controller.solver) + " N=" + std::to_string(sc.agents.size()));
  std::vector<double> step_ms, agent_ms, iterations;
  bool converged = true;
  double real_time_share = 0.0;
  for (auto _ : state) {
    coop::run::Recorder recorder(sc);
    const auto result = coop::sim::run_inproc(sc, recorder);
    converged = converged && result.summary.converged;
    int own = 0, all = 0;
    for (const auto& [name, counts] : result.summary.solver_steps)
      for (const auto& [solver, n] : counts) {
        all += n;
        if (solver == coop::ocp::to_string(sc.controller.solver)) own += n;
      }
    real_time_share = all > 0 ? static_cast<double>(own) / all : 0.0;
    for (const auto& step : recorder.steps()) {
      if (step.solves.empty()) continue;
      double ms = 0.0;
      int its = 0;
      for (const auto& s : step.solves) {
        ms += s.solve_time_ms;
        agent_ms.push_back(s.solve_time_ms);
        its = std::max(its, s.iterations);
      }
      step_ms.push_back(ms);
      iterations.push_back(its);
    }
  }
  const auto t = coop::run::stats_of(step_ms);
  const auto a = coop::run::stats_of(agent_ms);
  const auto it = coop::run::stats_of(iterations);
  state.counters["step_ms_median"] = t.median;
  state.counters["step_ms_p90"] = t.p90;
  state.counters["step_ms_max"] = t.max;
  state.counters["agent_ms_median"] = a.median;
  state.counters["iterations_median"] = it.median;
  state.counters["own_share"] = real_time_share;  // steps planned by the chosen solver (the rest: Ipopt's)
  state.counters["converged"] = converged ? 1 : 0;
}

void horizons(benchmark::internal::Benchmark* b) {
  for (int solver = 0; solver < 3; ++solver)
    for (int horizon : {3, 10, 20}) b->Args({solver, horizon});
}
// the dynamic runs at the thesis' horizon (`thesis`) and at 10 and 20
void dynamic_horizons(benchmark::internal::Benchmark* b, int thesis) {
  for (int solver = 0; solver < 3; ++solver)
    for (int horizon : {thesis, 10, 20}) b->Args({solver, horizon});
}
void short_horizon(benchmark::internal::Benchmark* b) {
  for (int solver = 0; solver < 3; ++solver) b->Args({solver, 3});
}

void BM_Cnmpc521(benchmark::State& state) { closed_loop(state, "thesis-5.2.1-kinematic-cnmpc.yaml"); }
// the same with the CNMPC's RK4 flow instead of the default Euler (docs/ocp.md: what each models)
void BM_Cnmpc521Rk4(benchmark::State& state) { closed_loop(state, "thesis-5.2.1-kinematic-cnmpc.yaml", true); }
void BM_Dnmpc522(benchmark::State& state) { closed_loop(state, "thesis-5.2.2-kinematic-dnmpc.yaml"); }
void BM_CnmpcTeam4(benchmark::State& state) { closed_loop(state, "team-4-kinematic-cnmpc.yaml"); }
void BM_DnmpcTeam4(benchmark::State& state) { closed_loop(state, "team-4-kinematic-dnmpc.yaml"); }
void BM_CnmpcTeam8(benchmark::State& state) { closed_loop(state, "team-8-kinematic-cnmpc.yaml"); }
void BM_DnmpcTeam8(benchmark::State& state) { closed_loop(state, "team-8-kinematic-dnmpc.yaml"); }
void BM_DynamicCnmpc511(benchmark::State& state) { closed_loop(state, "thesis-5.1.1-dynamic-cnmpc.yaml"); }
void BM_DynamicDnmpc512(benchmark::State& state) { closed_loop(state, "thesis-5.1.2-dynamic-dnmpc.yaml"); }
BENCHMARK(BM_DynamicCnmpc511)->Apply([](auto* b) { dynamic_horizons(b, 4); })->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_DynamicDnmpc512)->Apply([](auto* b) { dynamic_horizons(b, 5); })->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_Cnmpc521)->Apply(horizons)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_Cnmpc521Rk4)->Apply(horizons)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_Dnmpc522)->Apply(horizons)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_CnmpcTeam4)->Apply(short_horizon)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_DnmpcTeam4)->Apply(short_horizon)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_CnmpcTeam8)->Apply(short_horizon)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_DnmpcTeam8)->Apply(short_horizon)->Iterations(1)->Unit(benchmark::kSecond);

// The real-time iteration split into preparation and feedback (as the DDS participants run it): per step, what
// is left on the chain once the state (and the leader's plan) is in, against the same controllers unsplit, in
// one run (both plan the same, to the bit). Counters: unsplit_ms / feedback_ms / prepare_ms (medians of the
// chain: the leader's and the follower's summed; CNMPC: its one solve); DNMPC also each agent's own:
// leader_ms / follower_ms (unsplit), leader_feedback_ms / follower_feedback_ms. Argument: horizon.
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

void report_split(benchmark::State& state, std::vector<double>& unsplit, std::vector<double>& feedback,
                  std::vector<double>& prepare) {
  const auto u = coop::run::stats_of(unsplit), f = coop::run::stats_of(feedback), p = coop::run::stats_of(prepare);
  state.counters["unsplit_ms"] = u.median;
  state.counters["feedback_ms"] = f.median;
  state.counters["prepare_ms"] = p.median;
  state.counters["feedback_share"] = u.median > 0 ? f.median / u.median : 0.0;
}

void BM_RtiSplitDnmpc522(benchmark::State& state) {
  auto sc = coop::scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  sc.controller.solver = coop::ocp::SolverKind::rti;
  sc.horizon = static_cast<int>(state.range(0));
  std::vector<double> unsplit, feedback, prepare, leader_ms, follower_ms, leader_feedback, follower_feedback;
  for (auto _ : state) {
    coop::control::DnmpcAgent leader(sc, 0), follower(sc, 1), leader_u(sc, 0), follower_u(sc, 1);
    std::vector<Eigen::VectorXd> q = {sc.agents[0].initial, sc.agents[1].initial};
    for (int k = 0; k < sc.steps(); ++k) {
      auto t0 = Clock::now();
      leader_u.step(q[0], nullptr, {});
      const double leader_whole = ms_since(t0);
      const auto plan_u = leader_u.object_plan();
      const auto t1 = Clock::now();
      follower_u.step(q[1], &plan_u, {});
      const double follower_whole = ms_since(t1), whole = ms_since(t0);
      t0 = Clock::now();
      const auto& lp = leader.step(q[0], nullptr, {});
      const double leader_fed = ms_since(t0);
      const auto plan = leader.object_plan();
      const auto t2 = Clock::now();
      const auto& fp = follower.step(q[1], &plan, {});
      const double follower_fed = ms_since(t2), fed = ms_since(t0);
      if (k > 0) {  // the first step is Ipopt's cold start
        unsplit.push_back(whole);
        feedback.push_back(fed);
        leader_ms.push_back(leader_whole);
        follower_ms.push_back(follower_whole);
        leader_feedback.push_back(leader_fed);
        follower_feedback.push_back(follower_fed);
      }
      q[0] += sc.sampling_time_s * lp.inputs[0];
      q[1] += sc.sampling_time_s * fp.inputs[0];
      t0 = Clock::now();
      leader.prepare();
      follower.prepare();
      prepare.push_back(ms_since(t0));
    }
  }
  report_split(state, unsplit, feedback, prepare);
  state.counters["leader_ms"] = coop::run::stats_of(leader_ms).median;
  state.counters["follower_ms"] = coop::run::stats_of(follower_ms).median;
  state.counters["leader_feedback_ms"] = coop::run::stats_of(leader_feedback).median;
  state.counters["follower_feedback_ms"] = coop::run::stats_of(follower_feedback).median;
}

void BM_RtiSplitCnmpc521(benchmark::State& state) {
  auto sc = coop::scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.1-kinematic-cnmpc.yaml");
  sc.controller.solver = coop::ocp::SolverKind::rti;
  sc.horizon = static_cast<int>(state.range(0));
  std::vector<double> unsplit, feedback, prepare;
  for (auto _ : state) {
    coop::control::CnmpcTeam team(sc), team_u(sc);
    std::vector<Eigen::VectorXd> q;
    for (const auto& a : sc.agents) q.push_back(a.initial);
    for (int k = 0; k < sc.steps(); ++k) {
      auto t0 = Clock::now();
      team_u.step(q);
      const double whole = ms_since(t0);
      t0 = Clock::now();
      const auto rates = team.step(q);
      const double fed = ms_since(t0);
      if (k > 0) {
        unsplit.push_back(whole);
        feedback.push_back(fed);
      }
      for (std::size_t i = 0; i < q.size(); ++i) q[i] += sc.sampling_time_s * rates[i];
      t0 = Clock::now();
      team.prepare();
      prepare.push_back(ms_since(t0));
    }
  }
  report_split(state, unsplit, feedback, prepare);
}
BENCHMARK(BM_RtiSplitDnmpc522)->Arg(3)->Arg(10)->Arg(20)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_RtiSplitCnmpc521)->Arg(3)->Arg(10)->Arg(20)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

int main(int argc, char** argv) { return run_benchmarks_on_this_cpus_build(argc, argv); }
