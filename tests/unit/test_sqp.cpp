// The structured SQP against Ipopt on the thesis' kinematic OCPs (same problem, plans within 1e-6), at the
// start and mid-run beside the obstacle, from a cold start (the line search's work); and the controller's
// fallback from the real-time iteration to Ipopt.
#include <gtest/gtest.h>

#include <algorithm>

#include "coop/control/team_controller.hpp"
#include "coop/ocp/ipopt_solver.hpp"
#include "coop/ocp/sqp_solver.hpp"
#include "coop/ocp/transcription.hpp"

using namespace coop;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

const std::string kScenarios = std::string(COOP_SOURCE_DIR) + "/scenarios/";

struct Plans {
  std::vector<VectorXd> states, inputs;
  double objective = 0.0;  ///< with the soft rows' penalty
};

/// The state held still over the horizon: the cold start.
Plans held_still(const ocp::StageProblem& problem, const VectorXd& x0) {
  return {std::vector<VectorXd>(problem.horizon() + 1, x0),
          std::vector<VectorXd>(problem.horizon(), VectorXd::Zero(problem.input_dim()))};
}

Plans ipopt_plan(const ocp::StageProblem& problem, const VectorXd& x0, const Plans& guess) {
  ocp::IpoptSettings s;
  s.tolerance = 1e-11;
  s.max_iterations = 500;
  s.max_wall_time_s = 60;
  ocp::IpoptSolver ipopt(problem, s);
  ipopt.set_guess({guess.states, guess.inputs, {}, {}});
  const auto r = ipopt.solve(x0);
  EXPECT_EQ(r.status, ocp::SolveStatus::solved);
  return {ipopt.solution().states, ipopt.solution().inputs, r.objective};
}

/// Converged SQP from the same guess (no Ipopt help).
Plans sqp_plan(const ocp::StageProblem& problem, const VectorXd& x0, const Plans& guess, ocp::SolveResult* result) {
  ocp::SqpSettings s;
  s.step_tolerance = 1e-10;
  s.max_wall_time_s = 60;
  s.mode = ocp::SqpMode::converged;
  ocp::SqpSolver sqp(problem, s);
  sqp.set_guess({guess.states, guess.inputs, {}, {}});
  const auto r = sqp.solve(x0);
  EXPECT_TRUE(r.usable()) << to_string(r.status) << " after " << r.iterations << " iterations";
  *result = r;
  return {sqp.solution().states, sqp.solution().inputs, r.objective};
}

double plan_difference(const Plans& a, const Plans& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.states.size(); ++k) d = std::max(d, (a.states[k] - b.states[k]).lpNorm<Eigen::Infinity>());
  for (std::size_t k = 0; k < a.inputs.size(); ++k) d = std::max(d, (a.inputs[k] - b.inputs[k]).lpNorm<Eigen::Infinity>());
  return d;
}

/// Both solvers from the same guess (cold: the state held still; mid-run: the previous plan shifted, as the
/// controller does: a nonconvex OCP may have other local minima further away).
Plans expect_same_plans(const ocp::StageProblem& problem, const VectorXd& x0, const Plans& guess,
                        double tolerance = 1e-6) {
  const Plans ref = ipopt_plan(problem, x0, guess);
  ocp::SolveResult r;
  const Plans sqp = sqp_plan(problem, x0, guess, &r);
  EXPECT_LE(plan_difference(ref, sqp), tolerance);
  EXPECT_LE(sqp.objective, ref.objective + 1e-9) << "the SQP's optimum is at least as good";
  EXPECT_LT(r.iterations, 30);
  return ref;
}

/// The smallest obstacle function over the plan's predicted states (k >= 1): ~0 where the constraint is active.
double min_obstacle_function(const control::AgentProblem& p, const Plans& plan) {
  double least = 1e9;
  for (std::size_t k = 1; k < plan.states.size(); ++k) {
    const model::Pose5 pose = p.config().model.object_pose(plan.states[k]);
    for (const auto& o : p.config().obstacles)
      least = std::min(least, model::object_obstacle_function(pose.head<3>(), p.config().object_radius_m, o).value);
  }
  return least;
}

Plans shifted(const control::Plan& p) {
  Plans s{p.states, p.inputs};
  s.states.erase(s.states.begin());
  s.states.push_back(s.states.back());
  s.inputs.erase(s.inputs.begin());
  s.inputs.push_back(s.inputs.back());
  return s;
}

/// The DNMPC team of a scenario in closed loop (exact kinematic plant) for `steps` periods with Ipopt: the
/// agents' states then, their OCPs of that period (the follower's with the leader's plan) and their plans of
/// the period before, shifted (the warm start).
struct DnmpcMidRun {
  std::vector<VectorXd> q;
  std::vector<control::AgentProblem> problems;
  std::vector<Plans> guesses;
};

DnmpcMidRun run_dnmpc(scenario::Scenario sc, int steps) {
  sc.controller.solver = ocp::SolverKind::ipopt;
  control::DnmpcAgent leader(sc, 0), follower(sc, 1);
  DnmpcMidRun r;
  r.q = {sc.agents[0].initial, sc.agents[1].initial};
  r.guesses = {Plans{}, Plans{}};
  for (int k = 0;; ++k) {
    if (k == steps) {  // the problems of this period, before the agents solve them
      r.problems.clear();  // (problems copy, they do not assign: their terms point into their own config)
      r.problems.push_back(leader.problem());
      r.problems.push_back(follower.problem());
      if (k == 0) r.guesses = {held_still(leader.problem(), r.q[0]), held_still(follower.problem(), r.q[1])};
    }
    const auto& lp = leader.step(r.q[0], nullptr, {});
    const policy::ObjectPlan plan = leader.object_plan();
    if (k == steps) r.problems[1].set_leader_plan(plan.object_poses);
    const auto& fp = follower.step(r.q[1], &plan, {});
    if (k == steps) break;
    if (k == steps - 1) r.guesses = {shifted(lp), shifted(fp)};
    r.q[0] += sc.sampling_time_s * lp.inputs[0];
    r.q[1] += sc.sampling_time_s * fp.inputs[0];
  }
  return r;
}

}  // namespace

TEST(Sqp, MatchesIpoptOnTheThesisDnmpcProblemsAtTheStartAndBesideTheObstacle) {
  const auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  ASSERT_EQ(sc.agents[0].priority, 1);
  for (int steps : {0, 14}) {  // at 1.4 s the object passes the obstacle (clearance ~0 from 1.4 to 1.6 s)
    SCOPED_TRACE(steps);
    const DnmpcMidRun r = run_dnmpc(sc, steps);
    const Plans lp = expect_same_plans(r.problems[0], r.q[0], r.guesses[0]);
    expect_same_plans(r.problems[1], r.q[1], r.guesses[1]);
    const control::AgentProblem& leader = r.problems[0];
    if (steps > 0) {
      EXPECT_LT(min_obstacle_function(leader, lp), 2 * ocp::kHardRowTolerance) << "the obstacle row is active (at its bound, tightened by kHardRowTolerance)";
    }
  }
}

TEST(Sqp, MatchesIpoptWithSoftCouplingAndSoftObstacles) {
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  sc.controller.soft_coupling = true;
  sc.controller.soft_obstacles = true;
  const DnmpcMidRun r = run_dnmpc(sc, 14);
  // Ipopt's plan is only good to ~1e-6 here (its slacks of the L1 rows; it fails at tol 1e-14, moving its
  // answer by 1e-8 while the SQP's is the same from every start): within 2e-6, and no better an objective
  expect_same_plans(r.problems[0], r.q[0], r.guesses[0], 2e-6);
  expect_same_plans(r.problems[1], r.q[1], r.guesses[1], 2e-6);
}

TEST(Sqp, MatchesIpoptOnTheThesisCnmpcProblems) {
  for (const char* name : {"thesis-5.2.1-kinematic-cnmpc.yaml", "team-4-kinematic-cnmpc.yaml"}) {
    auto sc = scenario::load_scenario(kScenarios + name);
    sc.controller.solver = ocp::SolverKind::ipopt;  // the closed loop that leads there
    for (int steps : {0, 14}) {  // 5.2.1: at 1.4 s the object passes the obstacle (clearance ~1e-5 m)
      SCOPED_TRACE(std::string(name) + " at step " + std::to_string(steps));
      control::CnmpcTeam team(sc);
      std::vector<VectorXd> q;
      for (const auto& a : sc.agents) q.push_back(a.initial);
      Plans guess;
      for (int k = 0; k < steps; ++k) {
        const auto rates = team.step(q);
        for (std::size_t i = 0; i < q.size(); ++i) q[i] += sc.sampling_time_s * rates[i];
        guess = shifted(team.plan());
      }
      VectorXd x(team.problem().state_dim());
      x.head<model::kPoseDim>() = control::CnmpcTeam::mean_object_pose(sc.agent_models(), q);
      for (std::size_t i = 0; i < q.size(); ++i) x.segment(team.problem().agent_offset(static_cast<int>(i)), q[i].size()) = q[i];
      if (steps == 0) guess = held_still(team.problem(), x);
      expect_same_plans(team.problem(), x, guess);
    }
  }
}

TEST(Sqp, RealTimeIterationInTroubleIsReplacedByIpoptFromTheLastGoodPlan) {
  const auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  const control::AgentProblem problem = control::DnmpcAgent(sc, 0).problem();
  control::SolverSettings rti = control::solver_settings(sc);
  rti.kind = ocp::SolverKind::rti;
  rti.sqp.hessian = ocp::SqpHessian::gauss_newton;
  rti.sqp.trouble_violation = -1.0;  // every plan is "trouble"
  control::MpcController troubled(std::make_unique<control::AgentProblem>(problem), rti);
  control::MpcController reference(std::make_unique<control::AgentProblem>(problem), control::ipopt_settings(sc));
  VectorXd q = sc.agents[0].initial;
  for (int k = 0; k < 10; ++k) {
    const control::Plan& a = troubled.step(q);
    const control::Plan& b = reference.step(q);
    EXPECT_EQ(a.result.solver, ocp::SolverKind::ipopt);
    EXPECT_EQ(a.source, policy::PlanSource::solved);
    EXPECT_LE(plan_difference({a.states, a.inputs}, {b.states, b.inputs}), 1e-6) << "step " << k;
    q += sc.sampling_time_s * a.inputs[0];
  }
  EXPECT_EQ(troubled.ipopt_fallbacks(), 9) << "every step after the start-up";

  rti.sqp.trouble_violation = ocp::kHardRowTolerance;
  control::MpcController healthy(std::make_unique<control::AgentProblem>(problem), rti);
  q = sc.agents[0].initial;
  EXPECT_EQ(healthy.step(q).result.solver, ocp::SolverKind::ipopt) << "the start-up is Ipopt's";
  for (int k = 1; k < 10; ++k) {
    q += sc.sampling_time_s * healthy.plan().inputs[0];
    EXPECT_EQ(healthy.step(q).result.solver, ocp::SolverKind::rti);
  }
  EXPECT_EQ(healthy.ipopt_fallbacks(), 0);
}

// On the real-time clock a failed real-time step leaves Ipopt what is left of the step's budget; with less
// than a quarter of it left (here: a budget of 1 us, which the step itself uses up) the step is the previous
// plan moved on, without an Ipopt solve that would take the period and miss its deadline.
TEST(Sqp, AFailedRealTimeStepWithoutTimeLeftMovesThePlanOnInsteadOfCallingIpopt) {
  const auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  const control::AgentProblem problem = control::DnmpcAgent(sc, 0).problem();
  control::SolverSettings rti = control::solver_settings(sc);
  rti.kind = ocp::SolverKind::rti;
  rti.sqp.trouble_violation = -1.0;  // every plan is "trouble"
  rti.ipopt.max_wall_time_s = 1e-6;
  rti.startup_time_budget_s = 30.0;  // the cold start is not on the period's clock
  control::MpcController controller(std::make_unique<control::AgentProblem>(problem), rti);
  const VectorXd q = sc.agents[0].initial;
  const control::Plan first = controller.step(q);
  ASSERT_EQ(first.result.solver, ocp::SolverKind::ipopt);
  ASSERT_EQ(first.source, policy::PlanSource::solved);
  const VectorXd q1 = q + sc.sampling_time_s * first.inputs[0];
  const control::Plan& moved_on = controller.step(q1);
  EXPECT_EQ(moved_on.result.solver, ocp::SolverKind::rti) << "no Ipopt solve after the failed step";
  EXPECT_FALSE(moved_on.result.usable());
  EXPECT_EQ(moved_on.source, policy::PlanSource::fallback);
  EXPECT_EQ(moved_on.shifts, 1);
  EXPECT_LE((moved_on.inputs[0] - first.inputs[1]).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(controller.ipopt_fallbacks(), 1);
}

// 5.2.1's CNMPC past its obstacle (Euler, the Gauss-Newton RTI): one QP a step leaves the obstacle row broken
// by up to 1e-3 there, and 3 such steps went to Ipopt; up to two more Newton steps bring every plan within
// kHardRowTolerance of its rows and dynamics, and no step after the start-up is Ipopt's.
TEST(RealTimeIteration, CorrectionsKeepEveryPlanWithinTheHardRowTolerancePastTheObstacle) {
  const auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.1-kinematic-cnmpc.yaml");
  control::CnmpcTeam team(sc);
  std::vector<VectorXd> q0;
  for (const auto& a : sc.agents) q0.push_back(a.initial);
  VectorXd x0(team.problem().state_dim());
  x0.head<model::kPoseDim>() = control::CnmpcTeam::mean_object_pose(sc.agent_models(), q0);
  for (std::size_t i = 0; i < q0.size(); ++i) x0.segment(team.problem().agent_offset(static_cast<int>(i)), q0[i].size()) = q0[i];
  auto fallbacks_over_the_pass = [&](int corrections, int& fallbacks) {
    control::SolverSettings s = control::solver_settings(sc);
    ASSERT_EQ(s.kind, ocp::SolverKind::rti);
    s.sqp.rti_corrections = corrections;
    control::MpcController mpc(std::make_unique<control::TeamProblem>(team.problem()), s);
    VectorXd x = x0;
    for (int k = 0; k < 25; ++k) {  // the object passes the obstacle at 1.0-2.0 s
      const control::Plan& plan = mpc.step(x);
      ASSERT_TRUE(plan.result.usable()) << "step " << k;
      if (plan.result.solver == ocp::SolverKind::rti) {
        EXPECT_TRUE(plan.result.trouble.empty()) << "step " << k;
      }
      x = plan.states[1];
    }
    fallbacks = mpc.ipopt_fallbacks();
  };
  int without = -1, with = -1;
  fallbacks_over_the_pass(0, without);
  fallbacks_over_the_pass(2, with);
  EXPECT_GE(without, 3) << "one QP a step is not enough past the obstacle";
  EXPECT_EQ(with, 0);
}

// The real-time iteration split as acados': a follower prepared before its leader's plan of the cycle is in
// plans exactly what an unprepared one plans (the coupling rows refreshed), step after step.
TEST(RealTimeIteration, APreparedFollowerPlansExactlyWhatAnUnpreparedOneDoes) {
  scenario::Scenario sc = scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  sc.controller.solver = ocp::SolverKind::rti;
  control::DnmpcAgent leader(sc, 0), prepared(sc, 1), plain(sc, 1);
  std::vector<VectorXd> q = {sc.agents[0].initial, sc.agents[1].initial};
  for (int k = 0; k < 30; ++k) {
    const auto& lp = leader.step(q[0], nullptr, {});
    const policy::ObjectPlan plan = leader.object_plan();
    const auto& a = prepared.step(q[1], &plan, {});
    const auto& b = plain.step(q[1], &plan, {});
    ASSERT_EQ(a.inputs.size(), b.inputs.size());
    for (std::size_t i = 0; i < a.inputs.size(); ++i) ASSERT_EQ(a.inputs[i], b.inputs[i]) << "step " << k << " input " << i;
    for (std::size_t i = 0; i < a.states.size(); ++i) ASSERT_EQ(a.states[i], b.states[i]) << "step " << k << " state " << i;
    EXPECT_EQ(a.result.solver, b.result.solver);
    prepared.prepare();  // before the next state and the next leader plan
    q[0] += sc.sampling_time_s * lp.inputs[0];
    q[1] += sc.sampling_time_s * b.inputs[0];
  }
}

// Mehrotra's step length on the real-time iteration's QPs (ocp::real_time_qp_settings()) against the fixed
// fraction to the boundary, on the QPs of the 5.2.1 team's closed loop (every third step over the first 6 s,
// the obstacle's pass among them) and of the 5.2.2 leader's: the same solutions (to 1e-8), in fewer
// iterations (93 against 119 and 69 against 106 when written).
TEST(RealTimeIteration, MehrotrasStepsSolveItsQpsInFewerIterations) {
  for (const char* file : {"thesis-5.2.1-kinematic-cnmpc.yaml", "thesis-5.2.2-kinematic-dnmpc.yaml"}) {
    const auto sc = scenario::load_scenario(kScenarios + file);
    const control::SolverSettings s = control::solver_settings(sc);
    ASSERT_EQ(s.sqp.qp.step_rule, ocp::QpStepRule::mehrotra);
    std::unique_ptr<ocp::StageProblem> problem;
    VectorXd x;
    if (sc.scheme == scenario::Scheme::cnmpc) {
      control::CnmpcTeam team(sc);
      std::vector<VectorXd> q0;
      for (const auto& a : sc.agents) q0.push_back(a.initial);
      x.resize(team.problem().state_dim());
      x.head<model::kPoseDim>() = control::CnmpcTeam::mean_object_pose(sc.agent_models(), q0);
      for (std::size_t i = 0; i < q0.size(); ++i) x.segment(team.problem().agent_offset(static_cast<int>(i)), q0[i].size()) = q0[i];
      problem = std::make_unique<control::TeamProblem>(team.problem());
    } else {
      control::DnmpcAgent leader(sc, 0);
      x = sc.agents[0].initial;
      problem = std::make_unique<control::AgentProblem>(leader.problem());
    }
    control::MpcController mpc(std::move(problem), s);
    ocp::OcpQpSettings fixed_fraction = s.sqp.qp;
    fixed_fraction.step_rule = ocp::QpStepRule::fraction_to_boundary;
    int mehrotra = 0, fixed = 0;
    for (int k = 0; k < 60; ++k) {
      const control::Plan& plan = mpc.step(x);
      ASSERT_TRUE(plan.result.usable()) << file << ", step " << k;
      x = plan.states[1];
      if (k % 3 != 0) continue;
      ocp::SqpSolver rti(mpc.problem(), s.sqp);  // the next step's QP
      rti.set_guess(ocp::StageTrajectory{plan.states, plan.inputs, {}, {}}.shifted());
      rti.solve(x);
      const ocp::OcpQp& qp = rti.last_qp();
      ocp::OcpQpSolution a(qp.dims), b(qp.dims);
      ASSERT_EQ(ocp::RiccatiIpm(qp.dims, s.sqp.qp).solve(qp, a), ocp::QpStatus::solved) << file << ", step " << k;
      ASSERT_EQ(ocp::RiccatiIpm(qp.dims, fixed_fraction).solve(qp, b), ocp::QpStatus::solved) << file << ", step " << k;
      mehrotra += a.iterations;
      fixed += b.iterations;
      for (int j = 0; j <= qp.dims.horizon; ++j)
        EXPECT_LE((a.z[j] - b.z[j]).lpNorm<Eigen::Infinity>(), 1e-8) << file << ", step " << k << ", stage " << j;
    }
    EXPECT_LT(mehrotra, 0.85 * fixed) << file << ": " << mehrotra << " against " << fixed << " iterations";
  }
}

// A DNMPC agent's real-time QP from its last one moved on (SqpSettings::warm_start_qp, on for the DNMPC in
// control::solver_settings): the 5.2.2 follower's closed loop, stepped by the warm-started controller and
// followed by a cold-started one from the same states and leader plans, plans the same (to 1e-6 rad/s, the
// QPs' 1e-10 amplified over the run) in fewer interior-point iterations (294 against 434 when written); and
// with the leader's plan frozen (it no longer fits the plan moved on: a warm start that kept the last slacks
// and multipliers stalled there in 21 of 96 QPs) in no more (100 against 140), none handed to Ipopt.
TEST(RealTimeIteration, AFollowersWarmStartSolvesItsQpsInFewerIterations) {
  const auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  control::SolverSettings warm = control::solver_settings(sc), cold = warm;
  ASSERT_EQ(warm.kind, ocp::SolverKind::rti);
  ASSERT_TRUE(warm.sqp.warm_start_qp);
  cold.sqp.warm_start_qp = false;
  control::DnmpcAgent leader(sc, 0);
  const control::AgentProblem follower = control::DnmpcAgent(sc, 1).problem();
  control::MpcController a(std::make_unique<control::AgentProblem>(follower), warm), b(std::make_unique<control::AgentProblem>(follower), cold);
  VectorXd q0 = sc.agents[0].initial, q1 = sc.agents[1].initial;
  int warm_iterations = 0, cold_iterations = 0;
  for (int k = 0; k < 60; ++k) {
    const control::Plan& lp = leader.step(q0, nullptr, {});
    const auto poses = leader.object_plan().object_poses;
    for (auto* mpc : {&a, &b}) dynamic_cast<control::AgentProblem&>(mpc->problem()).set_leader_plan(poses);
    const control::Plan& pa = a.step(q1);
    const control::Plan& pb = b.step(q1);
    ASSERT_TRUE(pa.result.usable() && pb.result.usable()) << "step " << k;
    if (k > 0) {  // the first step is Ipopt's
      ASSERT_EQ(pa.result.solver, ocp::SolverKind::rti) << "step " << k;
      warm_iterations += pa.result.qp_iterations;
      cold_iterations += pb.result.qp_iterations;
      EXPECT_LE((pa.inputs[0] - pb.inputs[0]).lpNorm<Eigen::Infinity>(), 1e-6) << "step " << k;
    }
    q0 += sc.sampling_time_s * lp.inputs[0];
    q1 += sc.sampling_time_s * pa.inputs[0];
  }
  EXPECT_LT(warm_iterations, 0.8 * cold_iterations) << warm_iterations << " against " << cold_iterations << " iterations";
  EXPECT_EQ(a.ipopt_fallbacks(), 0);
  // the leader's plan frozen at the last one, the follower held where it is
  warm_iterations = cold_iterations = 0;
  for (int k = 0; k < 20; ++k) {
    const control::Plan& pa = a.step(q1);
    const control::Plan& pb = b.step(q1);
    ASSERT_TRUE(pa.result.usable() && pb.result.usable()) << "frozen, step " << k;
    warm_iterations += pa.result.qp_iterations;
    cold_iterations += pb.result.qp_iterations;
  }
  EXPECT_EQ(a.ipopt_fallbacks(), 0);
  EXPECT_LE(warm_iterations, cold_iterations) << warm_iterations << " against " << cold_iterations << " iterations, frozen";
}

// A warm start refits the dynamics' multipliers to the rows' moved-on and clamped ones (RiccatiIpm's
// fit_dynamics_multipliers): the 5.2.2 leader's real-time QPs over its closed loop take 2 interior-point
// iterations at the median (3 with the last multipliers moved on alone: 94 of its 199 QPs took 2, now 139).
TEST(RealTimeIteration, ALeadersWarmStartedQpsTakeTwoIterationsAtTheMedian) {
  const auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  control::DnmpcAgent leader(sc, 0);
  VectorXd q = sc.agents[0].initial;
  std::vector<int> iterations;
  for (int k = 0; k < sc.steps(); ++k) {
    const control::Plan& p = leader.step(q, nullptr, {});
    ASSERT_TRUE(p.result.usable()) << "step " << k;
    if (k > 0) {  // the first step is Ipopt's
      ASSERT_EQ(p.result.solver, ocp::SolverKind::rti) << "step " << k;
      iterations.push_back(p.result.qp_iterations);
    }
    q += sc.sampling_time_s * p.inputs[0];
  }
  ASSERT_EQ(iterations.size(), 199u);
  std::nth_element(iterations.begin(), iterations.begin() + 99, iterations.end());
  EXPECT_EQ(iterations[99], 2);
}

namespace {

// Another problem's stages, its evaluations counted, its stages alike or not as told, its derivative parameters
// bumped at will (a change the solver must see).
class CountedProblem : public ocp::StageProblem {
 public:
  CountedProblem(std::unique_ptr<ocp::StageProblem> inner, bool alike) : inner_(std::move(inner)), alike_(alike) {}
  std::unique_ptr<ocp::StageData> make_data(int stage) const override { return inner_->make_data(stage); }
  int state_dim() const override { return inner_->state_dim(); }
  int input_dim() const override { return inner_->input_dim(); }
  int horizon() const override { return inner_->horizon(); }
  std::vector<int> state_blocks() const override { return inner_->state_blocks(); }
  int constraint_dim(int stage) const override { return inner_->constraint_dim(stage); }
  ocp::ConstraintBounds constraint_bounds(int stage) const override { return inner_->constraint_bounds(stage); }
  void state_bounds(int stage, VectorXd& lo, VectorXd& hi) const override { inner_->state_bounds(stage, lo, hi); }
  void input_bounds(int stage, VectorXd& lo, VectorXd& hi) const override { inner_->input_bounds(stage, lo, hi); }
  double soft_penalty() const override { return inner_->soft_penalty(); }
  unsigned long value_parameter_version() const override { return inner_->value_parameter_version(); }
  unsigned long derivative_parameter_version() const override { return inner_->derivative_parameter_version() + bumps; }
  void refresh_parameter_rows(int stage, const ocp::ConstVec& x, ocp::StageData& data, ocp::StageValues& out) const override {
    inner_->refresh_parameter_rows(stage, x, data, out);
  }
  bool stages_alike() const override { return alike_; }
  void evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageData& data, ocp::StageValues& out) const override {
    ++evaluations;
    inner_->evaluate(stage, x, u, data, out);
  }
  void lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, double cost_weight, const ocp::ConstVec& dyn_mult,
                          const ocp::ConstVec& con_mult, ocp::StageData& data, MatrixXd& hessian) const override {
    inner_->lagrangian_hessian(stage, x, u, cost_weight, dyn_mult, con_mult, data, hessian);
  }
  ocp::StageProblem& inner() { return *inner_; }
  mutable int evaluations = 0;
  unsigned long bumps = 0;

 private:
  std::unique_ptr<ocp::StageProblem> inner_;
  bool alike_;
};

// two controllers' plans of one step the same to the bit, by the same solver
void expect_same_plans(const control::Plan& a, const control::Plan& b, int step) {
  ASSERT_EQ(a.result.solver, b.result.solver) << "step " << step;
  ASSERT_EQ(a.inputs.size(), b.inputs.size());
  for (std::size_t i = 0; i < a.inputs.size(); ++i) ASSERT_EQ(a.inputs[i], b.inputs[i]) << "step " << step << ", input " << i;
  for (std::size_t i = 0; i < a.states.size(); ++i) ASSERT_EQ(a.states[i], b.states[i]) << "step " << step << ", state " << i;
}

}  // namespace

// The real-time iteration's preparation takes the last step's evaluation where it still holds: the terminal
// stage's (x_N did not move) for every problem, and for a team, whose stages 1 .. N-1 are alike, stage k + 1's
// for stage k after the shift. The 5.2.1 team's closed loop (horizon 10) planned so and by evaluating every
// stage again is the same to the bit; its preparation evaluates one stage (N-1) instead of N - 1, and all N once a
// derivative parameter changed since the step.
TEST(RealTimeIteration, ThePreparationTakesTheStepsEvaluationMovedOnAndPlansTheSame) {
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.1-kinematic-cnmpc.yaml");
  sc.horizon = 10;  // 8 stages moved on
  control::CnmpcTeam team(sc);
  ASSERT_TRUE(team.problem().stages_alike());
  std::vector<VectorXd> q0;
  for (const auto& a : sc.agents) q0.push_back(a.initial);
  VectorXd x(team.problem().state_dim());
  x.head<model::kPoseDim>() = control::CnmpcTeam::mean_object_pose(sc.agent_models(), q0);
  for (std::size_t i = 0; i < q0.size(); ++i) x.segment(team.problem().agent_offset(static_cast<int>(i)), q0[i].size()) = q0[i];
  const control::SolverSettings s = control::solver_settings(sc);
  ASSERT_EQ(s.kind, ocp::SolverKind::rti);
  auto counted = [&](bool alike) {
    return std::make_unique<CountedProblem>(std::make_unique<control::TeamProblem>(team.problem()), alike);
  };
  control::MpcController moved(counted(true), s), evaluated(counted(false), s);
  auto& moved_problem = dynamic_cast<CountedProblem&>(moved.problem());
  auto& evaluated_problem = dynamic_cast<CountedProblem&>(evaluated.problem());
  const int n = moved.problem().horizon();
  ASSERT_GE(n, 3);
  int rti_steps = 0;
  for (int k = 0; k < 60; ++k) {  // past the obstacle (1.0-2.0 s)
    const control::Plan& a = moved.step(x);
    const control::Plan& b = evaluated.step(x);
    ASSERT_TRUE(a.result.usable()) << "step " << k;
    ASSERT_NO_FATAL_FAILURE(expect_same_plans(a, b, k));
    const bool rti = a.result.solver == ocp::SolverKind::rti;
    if (k == 30) ++moved_problem.bumps;  // as a parameter set after the step
    moved_problem.evaluations = evaluated_problem.evaluations = 0;
    moved.prepare();
    evaluated.prepare();
    if (rti) {
      ++rti_steps;
      EXPECT_EQ(moved_problem.evaluations, k == 30 ? n : 1) << "step " << k;
      EXPECT_EQ(evaluated_problem.evaluations, n - 1) << "step " << k;
    }
    x = a.states[1];
  }
  EXPECT_GE(rti_steps, 55);
}

// A follower's stages are alike but for the leader's plan (its coupling rows): its preparation moves the step's
// evaluation on, made with the last plan, and the rows are refreshed from the plan it has (a new one, or the
// same one frozen). The 5.2.2 follower's closed loop (horizon 10) planned so and by evaluating every stage
// again is the same to the bit.
TEST(RealTimeIteration, AFollowersPreparationMovesItsEvaluationOnAndRefreshesTheLeadersPlan) {
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  sc.controller.solver = ocp::SolverKind::rti;
  sc.horizon = 10;
  const control::SolverSettings s = control::solver_settings(sc);
  control::DnmpcAgent leader(sc, 0);
  const control::AgentProblem follower = control::DnmpcAgent(sc, 1).problem();
  ASSERT_TRUE(follower.stages_alike());
  auto counted = [&](bool alike) {
    return std::make_unique<CountedProblem>(std::make_unique<control::AgentProblem>(follower), alike);
  };
  control::MpcController moved(counted(true), s), evaluated(counted(false), s);
  auto& moved_problem = dynamic_cast<CountedProblem&>(moved.problem());
  VectorXd q0 = sc.agents[0].initial, q1 = sc.agents[1].initial;
  int rti_steps = 0;
  for (int k = 0; k < 60; ++k) {
    const control::Plan& lp = leader.step(q0, nullptr, {});
    const auto poses = leader.object_plan().object_poses;
    if (k < 40)  // then the plan frozen: the rows moved on are refreshed from the same plan
      for (auto* mpc : {&moved, &evaluated})
        dynamic_cast<control::AgentProblem&>(dynamic_cast<CountedProblem&>(mpc->problem()).inner()).set_leader_plan(poses);
    const control::Plan& a = moved.step(q1);
    const control::Plan& b = evaluated.step(q1);
    ASSERT_TRUE(a.result.usable()) << "step " << k;
    ASSERT_NO_FATAL_FAILURE(expect_same_plans(a, b, k));
    moved_problem.evaluations = 0;
    moved.prepare();
    evaluated.prepare();
    if (a.result.solver == ocp::SolverKind::rti) {
      ++rti_steps;
      EXPECT_EQ(moved_problem.evaluations, 1) << "step " << k;
    }
    q0 += sc.sampling_time_s * lp.inputs[0];
    q1 += sc.sampling_time_s * a.inputs[0];
  }
  EXPECT_GE(rti_steps, 55);
}
