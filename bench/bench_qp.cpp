// The QP solver alone (ocp::RiccatiIpm) on the QPs the real-time iteration solves: the 5.2.2 DNMPC leader's,
// its follower's and the 5.2.1 CNMPC's, at horizons 3, 10, 20 and 40. Each QP is taken from the closed loop
// (lock-step, in process, the RTI): at every 10th step the controller's problem and plan are copied into a fresh RTI solver,
// which solves that step once, and of those QPs the one that took the interior-point method the most
// iterations is benchmarked (the obstacle row binding: the hardest of the run); "free" is the first of them
// (step 10, no row near). Counters: ipm_iterations; the tolerance rows solve the same QP to 1e-8 and 1e-6,
// the last rows from the real-time iteration's start (ocp::real_time_qp_settings()).
// Run: build/bench/bench_qp --benchmark_counters_tabular=true   (docs/ocp.md has the table)
#include <benchmark/benchmark.h>

#include "cpu_variant_main.hpp"

#include <cmath>
#include <map>
#include <memory>

#include "coop/control/team_controller.hpp"
#include "coop/ocp/sqp_solver.hpp"

namespace {

using coop::ocp::OcpQp;
using coop::ocp::OcpQpSolution;
using coop::ocp::RiccatiIpm;

struct CapturedQps {
  std::unique_ptr<OcpQp> free, hardest;
  int hardest_step = 0;
};

int ipm_iterations(const OcpQp& qp, const coop::ocp::OcpQpSettings& settings) {
  RiccatiIpm ipm(qp.dims, settings);
  OcpQpSolution sol(qp.dims);
  ipm.solve(qp, sol);
  return sol.iterations;
}

// The QP an RTI solver on a copy of `problem`, warm-started at `plan` moved on one step (as the controller's
// RTI is), solves from `state`.
template <class Problem>
OcpQp qp_of(const Problem& problem, const coop::control::Plan& plan, const Eigen::VectorXd& state, const coop::ocp::SqpSettings& settings) {
  coop::ocp::SqpSolver solver(problem, settings);
  solver.set_guess(coop::ocp::StageTrajectory{plan.states, plan.inputs, {}, {}}.shifted());
  solver.solve(state);
  return solver.last_qp();
}

coop::scenario::Scenario scenario_at(const char* file, int horizon) {
  auto sc = coop::scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/" + file);
  sc.controller.solver = coop::ocp::SolverKind::rti;
  sc.horizon = horizon;
  return sc;
}

template <class Step>
CapturedQps capture(const coop::scenario::Scenario& sc, Step&& step) {
  CapturedQps c;
  int most = -1;
  const auto settings = coop::control::solver_settings(sc).sqp;
  for (int k = 0; k < sc.steps(); ++k) {
    auto qp = step(k);
    if (!qp) continue;
    const int its = ipm_iterations(*qp, settings.qp);
    if (!c.free) c.free = std::make_unique<OcpQp>(*qp);
    if (its > most) {
      most = its;
      c.hardest_step = k;
      c.hardest = std::move(qp);
    }
  }
  return c;
}

// the 5.2.2 leader's QPs, by horizon
const CapturedQps& leader_qps(int horizon) {
  static std::map<int, CapturedQps> cache;
  if (!cache.count(horizon)) {
    const auto sc = scenario_at("thesis-5.2.2-kinematic-dnmpc.yaml", horizon);
    const auto settings = coop::control::solver_settings(sc).sqp;
    coop::control::DnmpcAgent leader(sc, 0);
    Eigen::VectorXd q = sc.agents[0].initial;
    coop::control::Plan last;
    cache[horizon] = capture(sc, [&](int k) {
      std::unique_ptr<OcpQp> qp;
      if (k > 0 && k % 10 == 0) qp = std::make_unique<OcpQp>(qp_of(leader.problem(), last, q, settings));
      last = leader.step(q, nullptr, {});
      q += sc.sampling_time_s * leader.command(last, q);
      return qp;
    });
  }
  return cache[horizon];
}

// the 5.2.2 follower's QPs, by horizon (its problem holds the leader's plan of the cycle before)
const CapturedQps& follower_qps(int horizon) {
  static std::map<int, CapturedQps> cache;
  if (!cache.count(horizon)) {
    const auto sc = scenario_at("thesis-5.2.2-kinematic-dnmpc.yaml", horizon);
    const auto settings = coop::control::solver_settings(sc).sqp;
    coop::control::DnmpcAgent leader(sc, 0), follower(sc, 1);
    std::vector<Eigen::VectorXd> q = {sc.agents[0].initial, sc.agents[1].initial};
    coop::control::Plan last;
    cache[horizon] = capture(sc, [&](int k) {
      std::unique_ptr<OcpQp> qp;
      if (k > 0 && k % 10 == 0) qp = std::make_unique<OcpQp>(qp_of(follower.problem(), last, q[1], settings));
      const auto leader_plan = leader.step(q[0], nullptr, {});
      const auto object_plan = leader.object_plan();
      last = follower.step(q[1], &object_plan, {});
      q[0] += sc.sampling_time_s * leader.command(leader_plan, q[0]);
      q[1] += sc.sampling_time_s * follower.command(last, q[1]);
      return qp;
    });
  }
  return cache[horizon];
}

// the CNMPC's state of the agents' joints: the mean implied object pose, then each agent's q
Eigen::VectorXd team_state(const coop::control::TeamProblem& problem, const std::vector<Eigen::VectorXd>& q) {
  Eigen::VectorXd x(problem.state_dim());
  x.head<coop::model::kPoseDim>() = coop::control::CnmpcTeam::mean_object_pose(problem.config().agents, q);
  for (std::size_t i = 0; i < q.size(); ++i) x.segment(problem.agent_offset(static_cast<int>(i)), q[i].size()) = q[i];
  return x;
}

// the 5.2.1 team's QPs, by horizon
const CapturedQps& team_qps(int horizon) {
  static std::map<int, CapturedQps> cache;
  if (!cache.count(horizon)) {
    const auto sc = scenario_at("thesis-5.2.1-kinematic-cnmpc.yaml", horizon);
    const auto settings = coop::control::solver_settings(sc).sqp;
    coop::control::CnmpcTeam team(sc);
    std::vector<Eigen::VectorXd> q;
    for (const auto& a : sc.agents) q.push_back(a.initial);
    cache[horizon] = capture(sc, [&](int k) {
      std::unique_ptr<OcpQp> qp;
      if (k > 0 && k % 10 == 0) qp = std::make_unique<OcpQp>(qp_of(team.problem(), team.plan(), team_state(team.problem(), q), settings));
      const auto rates = team.step(q);
      for (std::size_t i = 0; i < q.size(); ++i) q[i] += sc.sampling_time_s * rates[i];
      return qp;
    });
  }
  return cache[horizon];
}

void solve_qp(benchmark::State& state, const OcpQp& qp, double tolerance, bool centred) {
  coop::ocp::OcpQpSettings settings = centred ? coop::ocp::real_time_qp_settings() : coop::ocp::OcpQpSettings{};
  settings.tolerance = tolerance;
  settings.acceptable_tolerance = std::max(settings.acceptable_tolerance, tolerance);
  RiccatiIpm ipm(qp.dims, settings);
  OcpQpSolution sol(qp.dims);
  for (auto _ : state) {
    for (auto& z : sol.z) z.setZero();
    benchmark::DoNotOptimize(ipm.solve(qp, sol));
  }
  state.counters["ipm_iterations"] = sol.iterations;
}

// arguments: horizon, which QP (0 free, 1 hardest), tolerance exponent (10: 1e-10, the default), and last
// (where 1) the real-time iteration's settings (ocp::real_time_qp_settings(): its start on the central path)
void qp_args(benchmark::internal::Benchmark* b) {
  for (int horizon : {3, 10, 20, 40})
    for (int which : {0, 1}) b->Args({horizon, which, 10, 0});
  for (int horizon : {3, 10, 20, 40})
    for (int tol : {8, 6}) b->Args({horizon, 1, tol, 0});
  for (int horizon : {3, 10, 20, 40})
    for (int which : {0, 1}) b->Args({horizon, which, 10, 1});
}

void run(benchmark::State& state, const CapturedQps& c) {
  const bool hardest = state.range(1) == 1;
  const bool centred = state.range(3) == 1;
  state.SetLabel(std::string(hardest ? "hardest, step " + std::to_string(c.hardest_step) : "free, step 10") + ", tol 1e-" +
                 std::to_string(state.range(2)) + (centred ? ", central start" : ""));
  solve_qp(state, hardest ? *c.hardest : *c.free, std::pow(10.0, -static_cast<double>(state.range(2))), centred);
}

void BM_QpDnmpc522Leader(benchmark::State& state) { run(state, leader_qps(static_cast<int>(state.range(0)))); }
void BM_QpDnmpc522Follower(benchmark::State& state) { run(state, follower_qps(static_cast<int>(state.range(0)))); }
void BM_QpCnmpc521(benchmark::State& state) { run(state, team_qps(static_cast<int>(state.range(0)))); }
BENCHMARK(BM_QpDnmpc522Leader)->Apply(qp_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_QpDnmpc522Follower)->Apply(qp_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_QpCnmpc521)->Apply(qp_args)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) { return run_benchmarks_on_this_cpus_build(argc, argv); }
