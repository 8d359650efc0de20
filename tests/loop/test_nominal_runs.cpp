// Nominal runs (noise-free, delay-free, lock-step, in process, hard coupling) of every kinematic scenario in
// scenarios/, with each solver: the controllers' prediction is the plant's motion and an accepted plan keeps its hard rows
// (tightened by ocp::kHardRowTolerance), so no sample of the object is inside an obstacle and no follower's
// grasp is outside its coupling bound, beyond round-off. The clearance between the samples is reported, not
// judged here (docs/ocp.md says how far the path dips between them). Against the same runs: the Riccati
// terminal cost, the delay compensation, the command latency's compensation and the state estimator.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "coop/control/team_controller.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/sim/kinematic_plant.hpp"
#include "loop_run.hpp"

using namespace coop;

namespace {

struct NominalCase {
  std::string file;
  ocp::SolverKind solver;
  scenario::TerminalCost terminal_cost = scenario::TerminalCost::diagonal_P;
  double follower_rate_share = -1.0;  // < 0: the file's
};

bool riccati(const NominalCase& c) { return c.terminal_cost == scenario::TerminalCost::riccati; }
bool followable(const NominalCase& c) { return c.follower_rate_share > 0; }

void PrintTo(const NominalCase& c, std::ostream* os) {
  *os << c.file << " " << ocp::to_string(c.solver) << (riccati(c) ? " riccati" : "") << (followable(c) ? " followable" : "");
}

// The share of their rates the leader's plan may ask of the followers in the "followable" cases.
constexpr double kFollowerRateShare = 0.8;

// Every kinematic scenario with the real-time iteration (the default), with the file's P and with the Riccati
// terminal cost; the converged solvers on every one but the 4- and 8-agent teams (the same problems as the
// 3-agent teams', larger: seconds each with Ipopt); and every DNMPC whose file leaves the leader blind to its
// followers with the leader's follower-rate rows (controller.follower_rate_share).
std::vector<NominalCase> cases() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(coop_test::kScenarios))
    if (e.path().extension() == ".yaml" && scenario::load_scenario(e.path().string()).model == scenario::Model::kinematic)
      files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  std::vector<NominalCase> out;
  for (const auto& f : files)
    for (auto s : {ocp::SolverKind::rti, ocp::SolverKind::sqp, ocp::SolverKind::ipopt})
      if (s == ocp::SolverKind::rti || (f.find("team-4") == std::string::npos && f.find("team-8") == std::string::npos)) out.push_back({f, s});
  for (const auto& f : files) out.push_back({f, ocp::SolverKind::rti, scenario::TerminalCost::riccati});
  for (const auto& f : files) {
    const auto sc = scenario::load_scenario(coop_test::kScenarios + f);
    if (sc.scheme == scenario::Scheme::dnmpc && sc.controller.follower_rate_share == 0.0)
      out.push_back({f, ocp::SolverKind::rti, scenario::TerminalCost::diagonal_P, kFollowerRateShare});
  }
  return out;
}

// a scenario of scenarios/ without noise or delay, lock-step, the plant alone
scenario::Scenario nominal(const std::string& file) {
  scenario::Scenario sc = scenario::load_scenario(coop_test::kScenarios + file);
  sc.simulation.position_noise_std_m = 0.0;
  sc.simulation.angle_noise_std_rad = 0.0;
  sc.simulation.delay_s = 0.0;
  sc.simulation.clock = scenario::Clock::lockstep;
  sc.simulation.devices = scenario::Devices::none;
  return sc;
}

class NominalRun : public ::testing::TestWithParam<NominalCase> {};

TEST_P(NominalRun, NoSampleEntersAnObstacleAndNoGraspLeavesItsBound) {
  scenario::Scenario sc = nominal(GetParam().file);
  sc.controller.soft_coupling = false;  // the noisy experiments' remedy: a penalty, no bound (docs/ocp.md)
  sc.controller.solver = GetParam().solver;
  sc.controller.terminal_cost = GetParam().terminal_cost;
  if (followable(GetParam())) sc.controller.follower_rate_share = GetParam().follower_rate_share;
  const auto r = coop_test::run_scenario(sc);
  const auto& s = r.summary;
  EXPECT_TRUE(s.converged);
  EXPECT_EQ(s.stops, 0);
  EXPECT_GE(s.min_obstacle_clearance_m, 0.0);
  EXPECT_LE(s.min_obstacle_clearance_between_samples_m, s.min_obstacle_clearance_m);
  EXPECT_LE(s.max_bound_violation, 1e-9);
  if (sc.scheme == scenario::Scheme::dnmpc) {
    ASSERT_TRUE(sc.coupling_tolerance);
    // every follower couples to every higher-ranked agent's plan: each pair of agents within the bound
    double bound = 1.0;
    if (GetParam().file == "thesis-6.3.2-experiment-dnmpc.yaml" && !riccati(GetParam()) && sc.controller.follower_rate_share == 0.0) {
      // with hard coupling the thesis' leader's turn at ~5.5 s asks more of the follower than its rate bounds
      // allow: its hard problem fails and the relaxed one plans it back (3 recovering steps), the grasp up to
      // 1.8 cm. The leader's follower-rate rows remove this (the case "followable" holds the bound).
      EXPECT_GT(s.recoveries, 0) << "the follower kept up: this case now holds the bound (drop the exception)";
      bound *= 3.0;  // DnmpcAgent's recovery reach: 3 coupling bounds
    } else {
      EXPECT_EQ(s.recoveries, 0);
    }
    EXPECT_LE(s.max_grasp_error_position_m, bound * sc.coupling_tolerance->position_m * 1.001);
    EXPECT_LE(s.max_grasp_error_angle_rad, bound * sc.coupling_tolerance->angle_rad * 1.001);
  } else {
    // the CNMPC has no coupling row: the agents' implied objects part by the Euler flow's drift (0.7-1.0 mm
    // measured on these runs), the object's orientation they agree on to round-off
    EXPECT_LE(s.max_grasp_error_position_m, 2e-3);
    EXPECT_LE(s.max_grasp_error_angle_rad, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryKinematicScenario, NominalRun, ::testing::ValuesIn(cases()), [](const auto& info) {
  std::string name = info.param.file.substr(0, info.param.file.size() - 5) + "_" + ocp::to_string(info.param.solver) +
                     (riccati(info.param) ? "_riccati" : "") + (followable(info.param) ? "_followable" : "");
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
});

// The Riccati terminal cost (controller.terminal_cost: riccati) on the thesis' runs, nominal: the horizon's
// tail charged the LQR's cost-to-go instead of the thesis' P. Measured (docs/ocp.md, "Terminal cost"): 5.2.2
// converges at 7.1 s instead of 17.2 s and ends 0.04 mm from the goal instead of 6.9 mm; 5.1.2 at 5.6 s
// instead of 21.0 s; 5.2.1 at 5.9 s instead of 7.7 s.
struct TerminalCostCase {
  std::string file;
  double converged_at_P_s, converged_at_riccati_s;  // as measured, each to within a sample
};

class TerminalCost : public ::testing::TestWithParam<TerminalCostCase> {};

TEST_P(TerminalCost, TheRiccatiWeightConvergesSoonerThanTheThesisP) {
  scenario::Scenario sc = nominal(GetParam().file);
  const auto given = coop_test::run_scenario(sc);
  sc.controller.terminal_cost = scenario::TerminalCost::riccati;
  const auto lqr = coop_test::run_scenario(sc);
  ASSERT_TRUE(given.summary.converged);
  ASSERT_TRUE(lqr.summary.converged);
  const double h = sc.sampling_time_s;
  EXPECT_NEAR(given.summary.converged_at_s, GetParam().converged_at_P_s, 1.01 * h);
  EXPECT_NEAR(lqr.summary.converged_at_s, GetParam().converged_at_riccati_s, 1.01 * h);
  EXPECT_LE(lqr.summary.final_error_position_m, given.summary.final_error_position_m + 1e-6);
  EXPECT_GE(lqr.summary.min_obstacle_clearance_m, 0.0);
  EXPECT_EQ(lqr.summary.stops, 0);
}

INSTANTIATE_TEST_SUITE_P(ThesisRuns, TerminalCost,
                         ::testing::Values(TerminalCostCase{"thesis-5.2.2-kinematic-dnmpc.yaml", 17.2, 7.1},
                                           TerminalCostCase{"thesis-5.2.1-kinematic-cnmpc.yaml", 7.7, 5.9},
                                           TerminalCostCase{"thesis-5.1.2-dynamic-dnmpc.yaml", 21.0, 5.6}),
                         [](const auto& info) {
                           std::string name = info.param.file.substr(7, info.param.file.size() - 12);
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

// Delay compensation (controller.measurement_delay): the kinematic plant moves exactly by the controllers'
// prediction, so a delayed run with its delay compensated is the delay-free run; uncompensated, the thesis'
// runs enter the obstacle (docs/ocp.md: 5.2.2 by 4.7 and 9.5 mm, 5.2.1 by 2.7 and 7.1 mm).
TEST(DelayCompensation, ACompensatedDelayOfOneOrTwoPeriodsIsTheDelayFreeRun) {
  for (const char* file : {"thesis-5.2.2-kinematic-dnmpc.yaml", "thesis-5.2.1-kinematic-cnmpc.yaml"}) {
    SCOPED_TRACE(file);
    const auto free = coop_test::run_scenario(nominal(file));
    for (double delay : {0.1, 0.2}) {
      SCOPED_TRACE(delay);
      scenario::Scenario sc = nominal(file);
      sc.simulation.delay_s = delay;
      const auto raw = coop_test::run_scenario(sc);
      EXPECT_LT(raw.summary.min_obstacle_clearance_m, -2e-3) << "the control: uncompensated, the delay costs clearance";
      sc.controller.measurement_delay_s = delay;
      const auto compensated = coop_test::run_scenario(sc);
      EXPECT_EQ(compensated.summary.converged_at_s, free.summary.converged_at_s);
      const auto& a = compensated.recorder->steps();
      const auto& b = free.recorder->steps();
      ASSERT_EQ(a.size(), b.size());
      double worst = 0.0;
      for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, (a[k].object_pose - b[k].object_pose).cwiseAbs().maxCoeff());
      EXPECT_LT(worst, 1e-8);
    }
  }
}

// The estimator (controller.estimator) under 2 mm / 2 mrad of measurement noise, 5.2.2 with its hard coupling,
// three seeds: measured (docs/ocp.md) the penetration 3.08 -> 0.89 mm summed, the grasp beyond its bound
// 9.6 -> 3.0 mm summed; held here to at most half the raw run's.
TEST(StateEstimation, TheFilterHalvesWhatNoiseCostsInClearanceAndGrasp) {
  double raw_penetration = 0.0, filtered_penetration = 0.0, raw_excess = 0.0, filtered_excess = 0.0;
  for (std::uint64_t seed : {1, 2, 3}) {
    scenario::Scenario sc = nominal("thesis-5.2.2-kinematic-dnmpc.yaml");
    sc.simulation.position_noise_std_m = 0.002;
    sc.simulation.angle_noise_std_rad = 0.002;
    sc.simulation.seed = seed;
    const double bound = sc.coupling_tolerance->position_m;
    const auto raw = coop_test::run_scenario(sc);
    sc.controller.estimator = scenario::EstimatorSpec{};
    const auto filtered = coop_test::run_scenario(sc);
    raw_penetration += std::max(0.0, -raw.summary.min_obstacle_clearance_m);
    filtered_penetration += std::max(0.0, -filtered.summary.min_obstacle_clearance_m);
    raw_excess += std::max(0.0, raw.summary.max_grasp_error_position_m - bound);
    filtered_excess += std::max(0.0, filtered.summary.max_grasp_error_position_m - bound);
  }
  EXPECT_GT(raw_penetration, 2e-3) << "the control: noise costs clearance";
  EXPECT_GT(raw_excess, 5e-3) << "the control: noise spreads the grasp";
  EXPECT_LT(filtered_penetration, 0.5 * raw_penetration);
  EXPECT_LT(filtered_excess, 0.5 * raw_excess);
}

// The leader's follower-rate rows (controller.follower_rate_share) on the curve around the column: without
// them the leader swings the object round its own base at 0.45 rad/s, the far follower would need 0.25 m/s of
// its 0.2, its hard problem fails and the team stops within 0.5 s (exit 1); with them (the file's 0.8) every
// team converges at 9.1 s, no follower ever recovering, every grasp within its bound (docs/ocp.md, "A leader
// its followers can follow").
TEST(FollowerRateRows, TheCurveStopsTheTeamWithoutThemAndConvergesWithThem) {
  for (const char* file : {"curve-team-2-kinematic-dnmpc.yaml", "curve-team-3-kinematic-dnmpc.yaml"}) {
    SCOPED_TRACE(file);
    scenario::Scenario sc = nominal(file);
    ASSERT_EQ(sc.controller.follower_rate_share, kFollowerRateShare);
    const auto with_rows = coop_test::run_scenario(sc);
    EXPECT_TRUE(with_rows.summary.converged);
    EXPECT_NEAR(with_rows.summary.converged_at_s, 9.1, 0.15);
    EXPECT_EQ(with_rows.summary.recoveries, 0);
    EXPECT_EQ(with_rows.summary.stops, 0);
    sc.controller.follower_rate_share = 0.0;
    const auto without = coop_test::run_scenario(sc);
    EXPECT_FALSE(without.summary.converged);
    EXPECT_GT(without.summary.stops, 200) << "the control: the thesis' leader asks what its follower cannot do";
    EXPECT_GT(without.summary.final_error_position_m, 0.7) << "the team never got under way";
  }
}

}  // namespace

namespace {

// The real-time clock's command latency, made repeatable: agent i's command acts latency_s[i] after the sample
// it answers, the plant holding its command before until then (as the sim's CommandHold does with commands
// that arrive within their period; a DNMPC follower's after its leader's). With
// controller.latency_compensation each controller plans over its own (the state predicted to the instant its
// command acts, the first stage the rest of the period: stage 1 is the next sample, DnmpcAgent::plan_latency).
run::Summary run_with_latency(const std::string& file, const std::vector<double>& latency_s, bool compensated) {
  scenario::Scenario sc = nominal(file);
  sc.simulation.clock = scenario::Clock::realtime;  // the clock the compensation is for
  // the plant here waits for the solves: no wall-clock budget (the real-time clock's is the period), so the
  // run does not depend on the machine's speed (under ASan team-3's CNMPC ran out of a 0.1 s budget and stopped)
  sc.controller.time_budget_s = 3600.0;
  sc.controller.latency_compensation = compensated;
  sc.controller.soft_coupling = false;
  control::TeamController controller(sc);
  if (compensated) controller.plan_latency(latency_s);
  sim::KinematicPlant plant(sc);
  run::Recorder recorder(sc);
  std::vector<Eigen::VectorXd> in_force;  // from the period's start until each agent's command acts
  for (const auto& a : sc.agents) in_force.push_back(Eigen::VectorXd::Zero(a.dof()));
  std::vector<double> acts = latency_s;  // the instants within a period at which a command changes
  acts.push_back(sc.sampling_time_s);
  std::sort(acts.begin(), acts.end());
  for (int k = 0; k < sc.steps(); ++k) {
    const std::vector<Eigen::VectorXd> q = plant.states();
    const control::TeamCommand cmd = controller.step(q);
    recorder.record(k * sc.sampling_time_s, q, cmd.inputs, cmd.reports, 0.0);
    double t = 0.0;
    for (double next : acts) {  // piecewise, each agent's command before its latency, its new one after
      if (next <= t) continue;
      for (std::size_t i = 0; i < in_force.size(); ++i)
        if (latency_s[i] <= t) in_force[i] = cmd.inputs[i];
      plant.advance(in_force, next - t);
      t = next;
    }
    in_force = cmd.inputs;
  }
  recorder.record(sc.steps() * sc.sampling_time_s, plant.states(), {}, std::vector<policy::SolveReport>{}, 0.0);
  return recorder.summary("inproc", 0.0);
}

}  // namespace

class CommandLatencyRun : public ::testing::TestWithParam<std::string> {};

TEST_P(CommandLatencyRun, CompensatedTheSamplesKeepTheNominalRunsGuarantees) {
  // 2 ms for the CNMPC's commands (all at once); a DNMPC's chain 2 ms for the leader and 1.5 ms more for each
  // rank after it (the 8-agent DNMPC's last follower acted 8.6 ms late over DDS here)
  const scenario::Scenario sc = nominal(GetParam());
  std::vector<double> latency(sc.agents.size(), 0.002);
  if (sc.scheme == scenario::Scheme::dnmpc)
    for (std::size_t i = 0; i < sc.agents.size(); ++i) latency[i] = 0.002 + 0.0015 * (sc.agents[i].priority - 1);
  const run::Summary raw = run_with_latency(GetParam(), latency, false);
  const run::Summary compensated = run_with_latency(GetParam(), latency, true);
  std::printf("%s: clearance %.3g m raw, %.3g m compensated; grasp %.5g m raw, %.5g m compensated\n", GetParam().c_str(),
              raw.min_obstacle_clearance_m, compensated.min_obstacle_clearance_m, raw.max_grasp_error_position_m,
              compensated.max_grasp_error_position_m);
  EXPECT_LT(raw.min_obstacle_clearance_m, 0.0) << "the latency no longer matters here: pick a case where it does";
  EXPECT_TRUE(compensated.converged);
  EXPECT_EQ(compensated.stops, 0);
  EXPECT_GE(compensated.min_obstacle_clearance_m, 0.0);
  EXPECT_LE(compensated.max_bound_violation, 1e-9);
  if (sc.scheme == scenario::Scheme::dnmpc) {
    ASSERT_TRUE(sc.coupling_tolerance);
    EXPECT_EQ(compensated.recoveries, 0);
    EXPECT_GT(raw.max_grasp_error_position_m, sc.coupling_tolerance->position_m * 1.001);
    EXPECT_LE(compensated.max_grasp_error_position_m, sc.coupling_tolerance->position_m * 1.001);
    EXPECT_LE(compensated.max_grasp_error_angle_rad, sc.coupling_tolerance->angle_rad * 1.001);
  }
}

INSTANTIATE_TEST_SUITE_P(ZeroMarginRuns, CommandLatencyRun,
                         ::testing::Values("thesis-5.2.1-kinematic-cnmpc.yaml", "thesis-5.2.2-kinematic-dnmpc.yaml",
                                           "team-3-kinematic-cnmpc.yaml", "team-3-kinematic-dnmpc.yaml",
                                           "team-8-kinematic-cnmpc.yaml", "team-8-kinematic-dnmpc.yaml"),
                         [](const auto& info) {
                           std::string name = info.param.substr(0, info.param.size() - 5);
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });
