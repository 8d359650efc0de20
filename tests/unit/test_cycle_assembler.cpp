// The record's cycle rules (cycle_assembler.hpp), each with samples in the order a loaded host may deliver
// them. Two robots of one joint, one controller, 3 steps; stamps in seconds.
#include <gtest/gtest.h>

#include "coop/run/cycle_assembler.hpp"

using coop::run::CycleAssembler;
using coop::run::SolveSample;
using Eigen::VectorXd;

namespace {

VectorXd v(double x) { return VectorXd::Constant(1, x); }

// the plant's true states of `cycle` for both robots, the rates of the cycle before being `applied`
void states(CycleAssembler& a, std::uint32_t cycle, double applied, double stamp) {
  for (std::size_t i = 0; i < 2; ++i) a.state(cycle, i, v(cycle + 0.1 * i), cycle == 0 ? VectorXd() : v(applied), stamp);
}

SolveSample solve(const std::string& name) {
  SolveSample s;
  s.name = name;
  return s;
}

}  // namespace

TEST(CycleAssembler, ACycleWaitsForTheNextCyclesStatesAndItsPlans) {
  CycleAssembler a(2, 1, 3);
  states(a, 0, 0, 10.0);
  EXPECT_FALSE(a.next());  // what the plant applied over 0 is in cycle 1's states
  states(a, 1, 0.5, 10.1);
  EXPECT_FALSE(a.next());  // the plan of 0
  a.plan(0, solve("agent-1"));
  const auto r = a.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->cycle, 0);
  ASSERT_EQ(r->q.size(), 2u);
  EXPECT_EQ(r->q[1], v(0.1));
  ASSERT_EQ(r->rates.size(), 2u);
  EXPECT_EQ(r->rates[0], v(0.5));
  ASSERT_EQ(r->solves.size(), 1u);
  EXPECT_FALSE(a.next());
  EXPECT_EQ(a.next_cycle(), 1);
}

TEST(CycleAssembler, OneRobotsStateMissingHoldsTheCycle) {
  CycleAssembler a(2, 0, 3);
  a.state(0, 0, v(0), VectorXd(), 0.0);
  a.state(1, 0, v(1), v(1), 0.1);
  a.state(1, 1, v(1), v(1), 0.1);
  EXPECT_FALSE(a.next());
  a.state(0, 1, v(0), VectorXd(), 0.0);
  EXPECT_TRUE(a.next());
}

TEST(CycleAssembler, ALatePlanIsNotWaitedForOnceThePlantIsTwoCyclesOn) {
  CycleAssembler a(2, 1, 5);
  states(a, 0, 0, 0.0);
  states(a, 1, 1, 0.1);
  EXPECT_FALSE(a.next());
  states(a, 2, 1, 0.2);
  const auto r = a.next();
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->solves.empty());
  a.plan(0, solve("agent-1"));  // too late: cycle 0 is recorded, the plan is dropped
  a.plan(1, solve("agent-1"));
  const auto r1 = a.next();
  ASSERT_TRUE(r1);
  EXPECT_EQ(r1->solves.size(), 1u);
}

TEST(CycleAssembler, TheLastCyclesPlansAreWaitedForUntilEveryParticipantHasEnded) {
  // the plant's "finished" overtook the controller's last plan: cycle N-1 has no cycle two on
  CycleAssembler a(2, 1, 2);
  states(a, 0, 0, 0.0);
  a.plan(0, solve("cnmpc"));
  states(a, 1, 1, 0.1);
  ASSERT_TRUE(a.next());
  states(a, 2, 1, 0.2);  // the final states
  EXPECT_FALSE(a.next()) << "cycle 1's plan is still on its way";
  a.plan(1, solve("cnmpc"));
  const auto r = a.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->solves.size(), 1u);
  // the final cycle: the states alone
  const auto last = a.next();
  ASSERT_TRUE(last);
  EXPECT_EQ(last->cycle, 2);
  EXPECT_TRUE(last->rates.empty());
  EXPECT_TRUE(a.done());
}

TEST(CycleAssembler, OnceEveryParticipantHasEndedAMissingPlanIsNoLongerWaitedFor) {
  CycleAssembler a(2, 1, 2);
  states(a, 0, 0, 0.0);
  a.plan(0, solve("cnmpc"));
  states(a, 1, 1, 0.1);
  ASSERT_TRUE(a.next());
  states(a, 2, 1, 0.2);
  EXPECT_FALSE(a.next());
  a.all_ended();
  const auto r = a.next();
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->solves.empty());
}

TEST(CycleAssembler, TheCycleTimeRunsToTheLastCommandOrToTheNextStatesWhenOneNeverCame) {
  CycleAssembler a(2, 0, 3);
  states(a, 0, 0, 10.0);
  a.command(0, 0, 10.0012);
  a.command(0, 1, 10.0030);
  states(a, 1, 0, 10.1);
  a.command(1, 0, 10.1005);  // robot 1's command of cycle 1 never comes
  states(a, 2, 0, 10.25);
  const auto r0 = a.next();
  ASSERT_TRUE(r0);
  EXPECT_NEAR(r0->cycle_ms, 3.0, 1e-9);
  const auto r1 = a.next();
  ASSERT_TRUE(r1);
  EXPECT_NEAR(r1->cycle_ms, 150.0, 1e-9);  // until the plant gave up and moved on
}

TEST(CycleAssembler, SamplesOfARecordedCycleAreIgnored) {
  CycleAssembler a(2, 0, 3);
  states(a, 0, 0, 0.0);
  states(a, 1, 0, 0.1);
  ASSERT_TRUE(a.next());
  states(a, 0, 9, 5.0);  // a duplicate of cycle 0, long after
  a.command(0, 0, 5.0);
  states(a, 2, 0, 0.2);
  const auto r = a.next();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->cycle, 1);
}

TEST(CycleAssembler, DynamicCyclesWaitForThePlantsSampleAndTakeTheAppliedInputsFromTheNext) {
  CycleAssembler a(2, 1, 2, true);
  auto plant = [&](std::uint32_t cycle, double applied, double energy) {
    coop::run::DynamicSample d;
    d.energy_j = energy;
    a.plant(cycle, cycle == 0 ? std::vector<VectorXd>() : std::vector<VectorXd>{v(applied), v(-applied)}, d);
  };
  // the true states carry the joint velocities (not what was applied): the assembler is given none
  for (std::uint32_t k = 0; k < 2; ++k)
    for (std::size_t i = 0; i < 2; ++i) a.state(k, i, v(k + 0.1 * i), VectorXd(), 10.0 + 0.1 * k);
  a.plan(0, solve("cnmpc"));
  EXPECT_FALSE(a.next()) << "cycle 0's plant sample is not in";
  plant(0, 0.0, 5.0);
  EXPECT_FALSE(a.next()) << "what was applied over 0 comes with cycle 1's plant sample";
  plant(1, 0.7, 6.0);
  const auto r = a.next();
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->dynamics);
  EXPECT_EQ(r->dynamics->energy_j, 5.0);
  ASSERT_EQ(r->rates.size(), 2u);
  EXPECT_EQ(r->rates[0], v(0.7));
  EXPECT_EQ(r->rates[1], v(-0.7));
  // the final cycle: its states and its plant sample
  for (std::size_t i = 0; i < 2; ++i) a.state(2, i, v(2.0), VectorXd(), 10.2);
  a.plan(1, solve("cnmpc"));
  plant(2, 0.1, 7.0);
  ASSERT_TRUE(a.next());
  const auto last = a.next();
  ASSERT_TRUE(last);
  EXPECT_EQ(last->cycle, 2);
  EXPECT_TRUE(last->rates.empty());
  EXPECT_EQ(last->dynamics->energy_j, 7.0);
  EXPECT_TRUE(a.done());
}
