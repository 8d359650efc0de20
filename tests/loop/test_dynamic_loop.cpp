// The dynamic controllers in closed loop, in one process, on the thesis' 5.1.1 (CNMPC) and 5.1.2 (DNMPC):
// on the full closed chain (with the robots' inner loops) and on the linearized plant (the thesis' own closed
// loop), with exact and with mismatched controller parameters: convergence, clearance, bounds, and the
// plant's own checks (the grasp constraints held, the energy balance).
#include <gtest/gtest.h>

#include "coop/run/recorder.hpp"
#include "coop/sim/inproc_run.hpp"
#include "loop_run.hpp"

using namespace coop;

namespace {

using coop_test::kScenarios;
using coop_test::LoopRun;
using coop_test::run_scenario;

scenario::Scenario load(const std::string& name, scenario::Plant plant, double model_scale = 1.0) {
  auto sc = scenario::load_scenario(kScenarios + name);
  sc.simulation.plant = plant;
  sc.controller.model_scale = model_scale;
  return sc;
}

void expect_task_done(const LoopRun& r) {
  const run::Summary& s = r.summary;
  EXPECT_TRUE(s.converged) << s.to_json();
  EXPECT_LE(s.final_error_position_m, r.scenario.goal_tolerance.position_m);
  EXPECT_LE(s.final_error_angle_rad, r.scenario.goal_tolerance.angle_rad);
  EXPECT_GE(s.min_obstacle_clearance_m, 0.0) << "every agent's implied object clears the obstacle";
  EXPECT_LE(s.max_bound_violation, 1e-9);
  EXPECT_EQ(s.stops, 0);
  ASSERT_TRUE(s.dynamics.has_value());
  if (r.scenario.simulation.plant == scenario::Plant::full) {
    EXPECT_LT(s.dynamics->max_position_residual, 1e-9) << "the grasps hold (projection)";
    EXPECT_LT(s.dynamics->max_velocity_residual, 1e-9);
    EXPECT_LT(s.dynamics->energy_balance_error_j, 1e-4) << "E(t) - E(0) = W(t)";
  }
}

}  // namespace

TEST(DynamicLoop, Thesis511CnmpcConvergesAroundTheObstacleOnTheFullPlant) {
  const LoopRun r = run_scenario(load("thesis-5.1.1-dynamic-cnmpc.yaml", scenario::Plant::full));
  expect_task_done(r);
  EXPECT_LT(r.summary.min_obstacle_clearance_m, 0.05) << "the obstacle is in the way";
  EXPECT_LT(r.summary.dynamics->max_internal_force, 1e-6) << "exact parameters: the inner loops agree";
}

TEST(DynamicLoop, Thesis511CnmpcConvergesOnTheLinearizedPlant) {
  expect_task_done(run_scenario(load("thesis-5.1.1-dynamic-cnmpc.yaml", scenario::Plant::linearized)));
}

TEST(DynamicLoop, Thesis512DnmpcConvergesAroundTheObstacleOnTheFullPlant) {
  const LoopRun r = run_scenario(load("thesis-5.1.2-dynamic-dnmpc.yaml", scenario::Plant::full));
  expect_task_done(r);
  EXPECT_GT(r.summary.dynamics->max_internal_force, 0.0) << "the agents' commands agree only to the coupling tolerance";
}

TEST(DynamicLoop, Thesis512DnmpcConvergesOnTheLinearizedPlant) {
  expect_task_done(run_scenario(load("thesis-5.1.2-dynamic-dnmpc.yaml", scenario::Plant::linearized)));
}

// The controller's masses and inertias (the NMPC's torque laws) off by 20% either way: the inner loops'
// tracking PD on their integrated references keeps 5.1.1 on its task (without it, at 0.8 the arms sagged out of
// their bounds within 2 s); for 5.1.2 the leader's PD holds the object and the follower is compliant in the
// object's directions (with a reference reset every period in those directions, 5.1.2 ended 1-5 m off or the
// integration failed; with each agent holding its own integrated reference it converged, but pushing 35-46 N
// through the grasp).
class DynamicMismatch : public ::testing::TestWithParam<double> {};

TEST_P(DynamicMismatch, Thesis511CnmpcWithControllerMassesAndInertiasOffBy20PercentStillConverges) {
  const LoopRun r = run_scenario(load("thesis-5.1.1-dynamic-cnmpc.yaml", scenario::Plant::full, GetParam()));
  expect_task_done(r);
  EXPECT_GT(r.summary.dynamics->max_internal_force, 1e-3) << "the mismatched laws disagree through the grasp";
}

TEST_P(DynamicMismatch, Thesis512DnmpcWithControllerMassesAndInertiasOffBy20PercentStillConverges) {
  const LoopRun r = run_scenario(load("thesis-5.1.2-dynamic-dnmpc.yaml", scenario::Plant::full, GetParam()));
  expect_task_done(r);
  EXPECT_LT(r.summary.converged_at_s, 23.0) << "as with exact masses (21.0 s)";
  EXPECT_LT(r.summary.dynamics->max_internal_force, 25.0) << "measured 10-18 N: the follower does not fight the leader";
}

INSTANTIATE_TEST_SUITE_P(Scale, DynamicMismatch, ::testing::Values(0.8, 1.2));

// Three agents (scenarios/make_team_scenarios.py): the thesis' pair and a third beside agent 1, on the full
// closed chain. Cut short after they converge (CNMPC at 4.4 s, DNMPC at 20.9 s here) to keep the test short.
TEST(DynamicLoop, ThreeAgentCnmpcTeamConvergesAroundTheObstacle) {
  auto sc = load("team-3-dynamic-cnmpc.yaml", scenario::Plant::full);
  sc.duration_s = 6.0;
  const LoopRun r = run_scenario(sc);
  expect_task_done(r);
  EXPECT_EQ(r.summary.dynamics->max_torque.size(), 3u);
  EXPECT_LT(r.summary.dynamics->max_internal_force, 1e-6) << "exact parameters and load shares: no squeeze";
}

TEST(DynamicLoop, ThreeAgentDnmpcTeamConvergesAroundTheObstacle) {
  auto sc = load("team-3-dynamic-dnmpc.yaml", scenario::Plant::full);
  sc.duration_s = 23.0;
  const LoopRun r = run_scenario(sc);
  expect_task_done(r);
  EXPECT_LE(r.summary.max_grasp_error_position_m, 1e-9) << "one rigid chain: the implied poses agree";
}

// The lab's hardware (WidowX on Nexus, the 6.3.1 experiment's geometry) with its masses, inertias and torque
// limits: the task within the servos' torques, none saturated (converged at 15.1 s here).
TEST(DynamicLoop, HardwareCnmpcConvergesWithinTheServosTorques) {
  auto sc = load("hardware-6.3.1-dynamic-cnmpc.yaml", scenario::Plant::full);
  sc.duration_s = 17.0;
  const LoopRun r = run_scenario(sc);
  expect_task_done(r);
  EXPECT_EQ(r.summary.dynamics->saturated_samples, 0);
  for (double tau : r.summary.dynamics->max_torque) EXPECT_LE(tau, 3.0) << "half the MX-64T's stall torque";
  // at rest at the goal, in the start's arm pose: each arm holds its half of the 0.1 kg box with the static
  // torques of docs/dynamics.md (0.48 N m at the shoulder and the elbow, 0.18 at the wrist)
  const auto& last = r.recorder->steps().back().dynamics->torque[0];
  EXPECT_NEAR(std::abs(last(3)), 0.48, 0.02);
  EXPECT_NEAR(std::abs(last(4)), 0.48, 0.02);
  EXPECT_NEAR(std::abs(last(5)), 0.18, 0.02);
}

// controller.torque_rows: the lab's team with its bases' force limited to 1.5 N (the run without limits asks 2.5 N).
// Without the rows the plant saturates the bases' forces (211 of 400 samples over 40 s here) and arrives late;
// with them the plan keeps 90 % of the limit (torque_headroom 0.1), nothing saturates and it converges sooner.
TEST(DynamicLoop, HardwareCnmpcWithTorqueRowsPlansWithinTheBasesForceLimits) {
  for (bool rows : {false, true}) {
    SCOPED_TRACE(rows ? "with torque rows" : "without");
    scenario::Scenario sc = load("hardware-6.3.1-dynamic-cnmpc.yaml", scenario::Plant::full);
    sc.duration_s = 22.0;  // converged at 20.4 s with the rows
    for (auto& a : sc.agents) {
      a.dynamics->torque_min.head(2).setConstant(-1.5);
      a.dynamics->torque_max.head(2).setConstant(1.5);
    }
    sc.controller.torque_rows = rows;
    const LoopRun r = run_scenario(sc);
    if (rows) {
      expect_task_done(r);
      EXPECT_EQ(r.summary.dynamics->saturated_samples, 0);
      for (double tau : r.summary.dynamics->max_torque) EXPECT_LE(tau, 1.5 * 0.9 + 1e-3);
    } else {
      EXPECT_GT(r.summary.dynamics->saturated_samples, 50);
      EXPECT_FALSE(r.summary.converged) << "saturated, it arrives after 22 s (26.9 s)";
    }
  }
}
