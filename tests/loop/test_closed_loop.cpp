// The kinematic controllers in closed loop on the thesis' scenarios 5.2.1 (CNMPC) and 5.2.2 (DNMPC) and on
// generated 3- and 4-agent teams, in one process: convergence, clearance, bounds, grasp error.
#include <gtest/gtest.h>

#include "coop/control/team_controller.hpp"
#include "coop/run/recorder.hpp"
#include "coop/sim/inproc_run.hpp"
#include "loop_run.hpp"

using namespace coop;

namespace {

using coop_test::kScenarios;
using coop_test::LoopRun;
using coop_test::run_scenario;

LoopRun run_file(const std::string& name) { return run_scenario(scenario::load_scenario(kScenarios + name)); }

void expect_task_done(const LoopRun& r) {
  const run::Summary& s = r.summary;
  EXPECT_TRUE(s.converged) << s.to_json();
  EXPECT_LE(s.final_error_position_m, r.scenario.goal_tolerance.position_m);
  EXPECT_LE(s.final_error_angle_rad, r.scenario.goal_tolerance.angle_rad);
  EXPECT_GE(s.min_obstacle_clearance_m, 0.0);
  EXPECT_LE(s.max_bound_violation, 1e-9);
  EXPECT_EQ(s.stops, 0);
  EXPECT_TRUE(s.failures().empty());
}

// The default solver, the real-time iteration, planned (nearly) every step: the first is Ipopt's, and a few
// passing the obstacle may be handed to it.
void expect_mostly_rti(const LoopRun& r) {
  ASSERT_EQ(r.scenario.controller.solver, ocp::SolverKind::rti) << "the default solver";
  ASSERT_FALSE(r.summary.solver_steps.empty());
  for (const auto& [controller, counts] : r.summary.solver_steps)
    EXPECT_GE(counts.count("rti") ? counts.at("rti") : 0, 180) << controller;
}

// Largest difference of the object's height between two runs of the same length.
double max_height_difference(const LoopRun& a, const LoopRun& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.recorder->steps().size(), b.recorder->steps().size()); ++k)
    worst = std::max(worst, std::abs(a.recorder->steps()[k].object_pose(2) - b.recorder->steps()[k].object_pose(2)));
  return worst;
}

}  // namespace

TEST(ClosedLoop, Thesis521CnmpcReachesTheGoalAroundTheObstacle) {
  const LoopRun r = run_file("thesis-5.2.1-kinematic-cnmpc.yaml");
  expect_task_done(r);
  expect_mostly_rti(r);
  EXPECT_LT(r.summary.final_error_position_m, 1e-3);  // model.md: the 5-D CNMPC gets to 0.16 mm
  EXPECT_LT(r.summary.min_obstacle_clearance_m, 1e-3) << "the obstacle constraint is active";
  auto free_sc = r.scenario;
  free_sc.obstacles.clear();
  const LoopRun free_run = run_scenario(free_sc);
  expect_task_done(free_run);
  EXPECT_GT(max_height_difference(r, free_run), 5e-3) << "without the obstacle the path is measurably different";
}

TEST(ClosedLoop, Thesis522DnmpcReachesTheGoalWithinTheCouplingBound) {
  const LoopRun r = run_file("thesis-5.2.2-kinematic-dnmpc.yaml");
  expect_task_done(r);
  expect_mostly_rti(r);
  EXPECT_LT(r.summary.min_obstacle_clearance_m, 1e-3) << "the obstacle constraint is active";
  const auto& eps = *r.scenario.coupling_tolerance;
  EXPECT_LE(r.summary.max_grasp_error_position_m, eps.position_m + 1e-9);
  EXPECT_LE(r.summary.max_grasp_error_angle_rad, eps.angle_rad + 1e-9);
  auto free_sc = r.scenario;
  free_sc.obstacles.clear();
  const LoopRun free_run = run_scenario(free_sc);
  expect_task_done(free_run);
  EXPECT_GT(max_height_difference(r, free_run), 5e-3);
}

TEST(ClosedLoop, ThreeAndFourAgentTeamsConverge) {
  for (const char* name : {"team-3-kinematic-dnmpc.yaml", "team-4-kinematic-dnmpc.yaml", "team-3-kinematic-cnmpc.yaml",
                           "team-4-kinematic-cnmpc.yaml"}) {
    SCOPED_TRACE(name);
    const LoopRun r = run_file(name);
    expect_task_done(r);
    expect_mostly_rti(r);
    EXPECT_EQ(r.summary.agents, name[5] - '0');
    if (r.scenario.scheme == scenario::Scheme::dnmpc) {
      // each follower is within eps of the leader, so two followers are within 2 eps of each other
      EXPECT_LE(r.summary.max_grasp_error_position_m, 2 * r.scenario.coupling_tolerance->position_m + 1e-9);
    }
  }
}

TEST(ClosedLoop, LeaderInAnyPriorityOrder) {
  // the same task with agent 2 as the leader
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  std::swap(sc.agents[0].priority, sc.agents[1].priority);
  expect_task_done(run_scenario(sc));
}

TEST(ClosedLoop, Rk4DiscretizationOfTheCnmpcAlsoConverges) {
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.1-kinematic-cnmpc.yaml");
  sc.controller.rk4 = true;
  expect_task_done(run_scenario(sc));
}

TEST(ClosedLoop, SolverThatNeverFinishesStopsTheTeamWithinBounds) {
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  sc.controller.time_budget_s = 1e-9;
  sc.duration_s = 1.0;
  const LoopRun r = run_scenario(sc);
  EXPECT_FALSE(r.summary.converged);
  EXPECT_GT(r.summary.stops, 0);
  EXPECT_LE(r.summary.max_bound_violation, 0.0);
  const auto f = r.summary.failures();
  EXPECT_NE(std::find(f.begin(), f.end(), "solver failure"), f.end());
  for (const auto& step : r.recorder->steps())
    for (std::size_t i = 0; i < step.q.size(); ++i) EXPECT_EQ(step.q[i], r.scenario.agents[i].initial);
}

TEST(ClosedLoop, MeasurementNoiseOfTheExperimentsIsTolerated) {
  for (const char* name : {"thesis-6.3.1-experiment-cnmpc.yaml", "thesis-6.3.2-experiment-dnmpc.yaml"}) {
    SCOPED_TRACE(name);
    const LoopRun r = run_file(name);
    EXPECT_GT(r.scenario.simulation.position_noise_std_m, 0.0);
    expect_task_done(r);
  }
}

TEST(ClosedLoop, AStoppedAgentStopsTheWholeTeam) {
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  control::TeamController team(sc);
  std::vector<Eigen::VectorXd> q;
  for (const auto& a : sc.agents) q.push_back(a.initial);
  const auto moving = team.step(q);
  EXPECT_GT(moving.inputs[0].norm(), 0.1);
  // an impossible coupling: the follower's measured state is far from the leader's object
  q[1](1) -= 0.2;
  control::TeamCommand cmd;
  for (int k = 0; k < 4; ++k) cmd = team.step(q);
  EXPECT_EQ(cmd.reports[1].source, policy::PlanSource::stopped);
  for (const auto& w : cmd.inputs) EXPECT_EQ(w, Eigen::VectorXd::Zero(6));
}

TEST(ClosedLoop, EverySolverDoesTheThesisTasks) {
  // rti is the default (the thesis and team tests above run it); Ipopt and converged SQP do the same tasks,
  // each planning (nearly) every step itself
  for (const char* name : {"thesis-5.2.1-kinematic-cnmpc.yaml", "thesis-5.2.2-kinematic-dnmpc.yaml"})
    for (auto kind : {ocp::SolverKind::ipopt, ocp::SolverKind::sqp}) {
      SCOPED_TRACE(std::string(name) + " with " + ocp::to_string(kind));
      auto sc = scenario::load_scenario(kScenarios + name);
      sc.controller.solver = kind;
      const LoopRun r = run_scenario(sc);
      expect_task_done(r);
      ASSERT_FALSE(r.summary.solver_steps.empty());
      for (const auto& [controller, counts] : r.summary.solver_steps) {
        const int own = counts.count(ocp::to_string(kind)) ? counts.at(ocp::to_string(kind)) : 0;
        EXPECT_GE(own, 190) << controller << ": of 200 steps (the first is Ipopt's, and any the real-time solver handed over)";
      }
    }
}


TEST(ClosedLoop, AFollowerWhoseCommandWasLostCatchesUpWithItsLeader) {
  // On the real-time clock a command lost on the way expires and the sim stops that robot for a period (CI saw
  // it over a link with 2 % loss): the follower stands while the leader moves on and dips under the obstacle.
  // Its hard-coupled problem is then infeasible; the follower must catch up (its relaxed problem plans) and
  // the team go on, not stand still (in one process) or drift apart (over DDS the leader went on alone).
  auto sc = scenario::load_scenario(kScenarios + "thesis-5.2.2-kinematic-dnmpc.yaml");
  const auto models = sc.agent_models();
  const auto& eps = *sc.coupling_tolerance;
  control::TeamController team(sc);
  std::vector<Eigen::VectorXd> q;
  for (const auto& a : sc.agents) q.push_back(a.initial);
  const auto spread = [&] { return (models[0].object_pose(q[0]) - models[1].object_pose(q[1])).head<3>().cwiseAbs().maxCoeff(); };
  constexpr int kLost = 12;  // the follower's commands of cycles 12 and 13 never come (as the leader dips)
  double lag = 0.0, worst_after = 0.0;
  int stopped = 0, recovering = 0, last_recovery = -1;
  for (int k = 0; k < 200; ++k) {
    const control::TeamCommand cmd = team.step(q);
    for (const auto& r : cmd.reports) {
      stopped += r.source == policy::PlanSource::stopped;
      if (r.source == policy::PlanSource::recovering) {
        ++recovering;
        last_recovery = k;
      }
    }
    for (std::size_t i = 0; i < q.size(); ++i)
      if (!(i == 1 && (k == kLost || k == kLost + 1))) q[i] += sc.sampling_time_s * cmd.inputs[i];
    if (k == kLost + 1) lag = spread();
    if (k > kLost + 10) worst_after = std::max(worst_after, spread());
  }
  EXPECT_GT(lag, eps.position_m) << "the lost commands put the follower outside the coupling bound";
  EXPECT_EQ(stopped, 0) << "no robot stopped";
  EXPECT_GE(last_recovery, kLost) << "the follower recovered by its relaxed problem";
  EXPECT_LE(last_recovery, kLost + 10) << "and for a few periods only (" << recovering << " steps)";
  EXPECT_LE(worst_after, eps.position_m * 1.001) << "within the coupling bound again";
  const model::Pose5 goal = models[0].object_pose(sc.agents[0].goal);
  EXPECT_LE((models[0].object_pose(q[0]) - goal).head<3>().norm(), sc.goal_tolerance.position_m) << "the team reached the goal";
}
