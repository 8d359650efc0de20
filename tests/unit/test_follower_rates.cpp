// control::FollowerRateRows: a DNMPC leader's rows on the joint rates each follower needs for the object twist
// the leader plans, against what they stand for: the follower's minimum-norm rates J_j^+ v for v = J_1 u at
// the team's heading (computed here by the model's pseudo-inverse at the follower's turned configuration), which
// give the follower the leader's twist exactly; and the rows in the leader's problem.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "coop/control/follower_rates.hpp"
#include "coop/control/kinematic_problems.hpp"
#include "coop/core/error.hpp"
#include "coop/scenario/scenario.hpp"

using namespace coop;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

const std::string kThesis = std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml";
const std::string kTeam = std::string(COOP_SOURCE_DIR) + "/scenarios/team-3-kinematic-dnmpc.yaml";

MatrixXd jacobian(const model::AgentModel& a, const VectorXd& q) {
  MatrixXd j(model::kPoseDim, a.dof());
  a.object_pose_jacobian(q, j);
  return j;
}

}  // namespace

TEST(FollowerRates, AreEachFollowersMinimumNormRatesForTheLeadersTwistAtAnyHeading) {
  const scenario::Scenario sc = scenario::load_scenario(kTeam);
  const auto models = sc.agent_models();
  std::vector<control::FollowerRates> followers;
  for (int j : {1, 2})
    followers.push_back(control::follower_rates(models[0], sc.agents[0].initial, models[j], sc.agents[j].initial, sc.agents[j].input_min,
                                                sc.agents[j].input_max, 0.8));
  const control::FollowerRateRows rows(models[0], followers);
  ASSERT_EQ(rows.rows(), 12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (double turn : {0.0, 0.7, 2.5, -1.9}) {
    // the team turned rigidly by `turn` about the origin, the arms as they started
    VectorXd q1 = sc.agents[0].initial;
    q1(2) += turn;
    VectorXd u(6);
    for (int c = 0; c < 6; ++c) u(c) = 0.5 * unit(rng);
    VectorXd r(12);
    MatrixXd jq(12, 6), ju(12, 6);
    rows.evaluate(q1, u, r, jq, ju);
    const VectorXd twist = jacobian(models[0], q1) * u;
    for (int f = 0; f < 2; ++f) {
      const int j = f + 1;
      VectorXd qj = sc.agents[j].initial;
      qj(2) += turn;
      const MatrixXd jj = jacobian(models[j], qj);
      const VectorXd expected = model::weighted_pseudo_inverse(jj, MatrixXd::Identity(6, 6)) * twist;
      EXPECT_LE((r.segment(6 * f, 6) - expected).cwiseAbs().maxCoeff(), 1e-12) << "turn " << turn << ", follower " << j;
      // with those rates the follower's grasp moves as the leader's
      EXPECT_LE((jj * r.segment(6 * f, 6) - twist).cwiseAbs().maxCoeff(), 1e-12) << "turn " << turn << ", follower " << j;
    }
    // linear in u: the rows are dr/du u
    EXPECT_LE((ju * u - r).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(FollowerRates, AskAShareOfTheFollowersBoundsAndNameWhatIsWrong) {
  const scenario::Scenario sc = scenario::load_scenario(kThesis);
  const auto models = sc.agent_models();
  const auto& leader = sc.agents[0];
  const auto& follower = sc.agents[1];
  const auto f = control::follower_rates(models[0], leader.initial, models[1], follower.initial, follower.input_min, follower.input_max, 0.8);
  EXPECT_LE((f.rate_max - 0.8 * follower.input_max).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LE((f.rate_min - 0.8 * follower.input_min).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(f.heading_offset_rad, 0.0, 1e-15);
  auto message = [&](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { control::follower_rates(models[0], leader.initial, models[1], follower.initial, follower.input_min, follower.input_max, 1.2); })
                .find("share of the follower's rates must be in (0, 1]"),
            std::string::npos);
  VectorXd lo = follower.input_min;
  lo(3) = 0.1;
  EXPECT_NE(message([&] { control::follower_rates(models[0], leader.initial, models[1], follower.initial, lo, follower.input_max, 0.8); })
                .find("must hold 0 (joint 3)"),
            std::string::npos);
  VectorXd straight = follower.initial;  // the arm stretched out: J has lost rank
  straight.tail(3).setZero();
  EXPECT_NE(message([&] { control::follower_rates(models[0], leader.initial, models[1], straight, follower.input_min, follower.input_max, 0.8); })
                .find("the follower's arm is singular at its start"),
            std::string::npos);
}

TEST(FollowerRates, AreTheLeadersLastRowsAtStagesBeforeTheHorizon) {
  const scenario::Scenario sc = scenario::load_scenario(kThesis);
  const auto models = sc.agent_models();
  control::AgentProblemConfig c(models[0]);
  c.horizon = 3;
  c.goal = sc.agents[0].goal;
  c.Q = c.P = c.R = VectorXd::Ones(6);
  c.state_min = sc.agents[0].state_min;
  c.state_max = sc.agents[0].state_max;
  c.input_min = sc.agents[0].input_min;
  c.input_max = sc.agents[0].input_max;
  c.obstacles = sc.obstacles;
  c.object_radius_m = 0.04;
  const control::AgentProblem plain(c);
  c.follower_rates.push_back(control::follower_rates(models[0], sc.agents[0].initial, models[1], sc.agents[1].initial, sc.agents[1].input_min,
                                                     sc.agents[1].input_max, 0.5));
  const control::AgentProblem leader(c);
  for (int k = 0; k <= 3; ++k) {
    const int extra = k < 3 ? 6 : 0;
    EXPECT_EQ(leader.constraint_dim(k), plain.constraint_dim(k) + extra) << "stage " << k;
    const auto b = leader.constraint_bounds(k);
    if (extra == 0) continue;
    // hard rows, tightened by the solvers' acceptance: 0.5 x 0.2 m/s and 0.5 x 0.7 rad/s, less 1e-6 at most
    EXPECT_NEAR(b.hi(b.hi.size() - 6), 0.1, 2e-6);
    EXPECT_LE(b.hi(b.hi.size() - 6), 0.1);
    EXPECT_NEAR(b.lo(b.lo.size() - 1), -0.35, 2e-6);
    EXPECT_FALSE(b.soft[b.soft.size() - 1]);
  }
  control::AgentProblemConfig follower = c;
  follower.follower = true;
  follower.coupling = {0.015, 0.05};
  EXPECT_THROW(control::AgentProblem{follower}, Error);
}
