// The DNMPC handoff's rules (plan_handoff.hpp), each on a fake clock. Agent 2 follows leader 1 and avoids
// agent 3; horizon 5; the first plans get 30 s, later ones 0.05 s.
#include <gtest/gtest.h>

#include "coop/policy/plan_handoff.hpp"

using coop::policy::ObjectPlan;
using coop::policy::PlanHandoff;
using Verdict = PlanHandoff::Verdict;

namespace {

// a plan whose pose k has x = base + k (so a shift is visible in x)
ObjectPlan plan_of(int id, double base, int horizon = 5) {
  ObjectPlan p;
  p.agent_id = id;
  for (int k = 0; k <= horizon; ++k) {
    coop::model::Pose5 pose = coop::model::Pose5::Zero();
    pose(0) = base + k;
    p.object_poses.push_back(pose);
    p.base_poses.push_back(Eigen::Vector3d(base + k, 0, 0));
  }
  return p;
}

PlanHandoff handoff() { return PlanHandoff({1, 3}, {5, 30.0, 0.05}); }

}  // namespace

TEST(PlanHandoff, WithEveryPlanOfTheCycleItSolvesAtOnce) {
  auto h = handoff();
  ASSERT_TRUE(h.state_arrived(0, 100.0));
  EXPECT_EQ(h.decide(100.0).verdict, Verdict::wait);
  h.plan_arrived(0, plan_of(1, 0));
  EXPECT_EQ(h.decide(100.0).verdict, Verdict::wait);  // agent 3's is still missing
  h.plan_arrived(0, plan_of(3, 10));
  const auto d = h.decide(100.001);
  EXPECT_EQ(d.verdict, Verdict::solve);
  EXPECT_EQ(d.cycle, 0u);
  ASSERT_EQ(d.plans.size(), 2u);
  EXPECT_EQ(d.plans.at(1).object_poses[0](0), 0.0);
  EXPECT_EQ(d.plans.at(3).object_poses[0](0), 10.0);
  EXPECT_EQ(h.late_handoffs(), 0);
  EXPECT_FALSE(h.pending());
}

TEST(PlanHandoff, APlanFromAnAgentNotAwaitedIsIgnored) {
  auto h = handoff();
  h.state_arrived(0, 0.0);
  h.plan_arrived(0, plan_of(1, 0));
  h.plan_arrived(0, plan_of(4, 0));
  EXPECT_EQ(h.decide(0.0).verdict, Verdict::wait);
}

TEST(PlanHandoff, TheFirstPlansGetTheStartUpWaitThenTheRobotHoldsStill) {
  auto h = handoff();
  h.state_arrived(0, 0.0);
  h.plan_arrived(0, plan_of(1, 0));
  EXPECT_EQ(h.decide(29.9).verdict, Verdict::wait);  // a cold first solve: up to 30 s
  const auto d = h.decide(30.1);
  EXPECT_EQ(d.verdict, Verdict::hold_still);  // agent 3's first plan is late by less than the horizon
  EXPECT_EQ(h.late_handoffs(), 1);
  EXPECT_NE(d.why.find("no plan yet"), std::string::npos);
}

TEST(PlanHandoff, APlanLatePastTheWaitIsUsedShiftedByItsAgeAndFlagged) {
  auto h = handoff();
  h.state_arrived(0, 0.0);
  h.plan_arrived(0, plan_of(1, 0));
  h.plan_arrived(0, plan_of(3, 10));
  EXPECT_EQ(h.decide(0.0).verdict, Verdict::solve);
  h.state_arrived(1, 0.1);
  h.plan_arrived(1, plan_of(3, 20));
  EXPECT_EQ(h.decide(0.15).verdict, Verdict::wait);  // exactly at the wait: still waiting (past it: late)
  const auto d = h.decide(0.1501);
  EXPECT_EQ(d.verdict, Verdict::solve_late);
  EXPECT_EQ(d.plans.at(1).object_poses[0](0), 1.0);  // the leader's cycle-0 plan moved on by one
  EXPECT_EQ(d.plans.at(1).object_poses[5](0), 5.0);  // the last pose held past the end
  EXPECT_EQ(d.plans.at(3).object_poses[0](0), 20.0);
  EXPECT_EQ(h.late_handoffs(), 1);
}

TEST(PlanHandoff, APlanAsOldAsTheHorizonStopsTheRobot) {
  auto h = handoff();
  h.state_arrived(0, 0.0);
  h.plan_arrived(0, plan_of(1, 0));
  h.plan_arrived(0, plan_of(3, 0));
  h.decide(0.0);
  for (std::uint32_t k = 1; k <= 4; ++k) {  // the leader goes quiet; agent 3 answers
    h.state_arrived(k, k * 0.1);
    h.plan_arrived(k, plan_of(3, 0));
    EXPECT_EQ(h.decide(k * 0.1 + 0.06).verdict, Verdict::solve_late) << k;
  }
  h.state_arrived(5, 0.5);
  h.plan_arrived(5, plan_of(3, 0));
  const auto d = h.decide(0.56);
  EXPECT_EQ(d.verdict, Verdict::stop);  // the leader's plan is 5 periods old: the horizon
  EXPECT_NE(d.why.find("agent-1"), std::string::npos) << d.why;
  EXPECT_EQ(h.late_handoffs(), 5);
}

TEST(PlanHandoff, APlanNeverReceivedCountsAsOneOfCycleMinusOne) {
  PlanHandoff h({1}, {3, 0.0, 0.0});  // no wait at all
  for (std::uint32_t k = 0; k < 2; ++k) {
    h.state_arrived(k, k);
    EXPECT_EQ(h.decide(k + 0.001).verdict, Verdict::hold_still) << k;  // age k + 1 < 3
  }
  h.state_arrived(2, 2.0);
  EXPECT_EQ(h.decide(2.001).verdict, Verdict::stop);  // age 3
}

TEST(PlanHandoff, APlanArrivingAfterTheHoldStartedIsUsedNextCycle) {
  auto h = handoff();
  h.state_arrived(0, 0.0);
  EXPECT_EQ(h.decide(31.0).verdict, Verdict::hold_still);
  h.plan_arrived(0, plan_of(1, 0));  // cycle 0's plans, after cycle 0 was answered by holding still
  h.plan_arrived(0, plan_of(3, 10));
  EXPECT_EQ(h.decide(31.0).verdict, Verdict::wait);  // nothing pending
  h.state_arrived(1, 31.1);
  EXPECT_EQ(h.decide(31.1).verdict, Verdict::wait);  // every plan has come once: the 0.05 s wait
  const auto d = h.decide(31.2);
  EXPECT_EQ(d.verdict, Verdict::solve_late);
  EXPECT_EQ(d.plans.at(1).object_poses[0](0), 1.0);
}

TEST(PlanHandoff, AStateOfACycleAlreadyAnsweredIsIgnored) {
  auto h = handoff();
  h.state_arrived(3, 0.0);
  h.plan_arrived(3, plan_of(1, 0));
  h.plan_arrived(3, plan_of(3, 0));
  EXPECT_EQ(h.decide(0.0).verdict, Verdict::solve);
  EXPECT_FALSE(h.state_arrived(3, 1.0));
  EXPECT_FALSE(h.state_arrived(2, 1.0));
  EXPECT_TRUE(h.state_arrived(4, 1.0));
}

TEST(PlanHandoff, ALeaderThatAvoidsNobodySolvesAtOnce) {
  PlanHandoff h({}, {5, 30.0, 0.05});
  h.state_arrived(0, 0.0);
  EXPECT_EQ(h.decide(0.0).verdict, Verdict::solve);
}

TEST(PlanHandoff, APlanOfALaterCycleIsKeptForItsCycleNeverUsedBefore) {
  // on the real-time clock the leader's plan of cycle 4 may come before this agent's state of 4, while it
  // still answers 3: cycle 3 is solved with the plans of 3, and the plans of 4 wait for cycle 4 (used at
  // cycle 3 they were shifted by -1: a read before the plan's first pose)
  auto h = handoff();
  h.state_arrived(3, 0.0);
  h.plan_arrived(3, plan_of(1, 30));
  h.plan_arrived(4, plan_of(1, 40));
  h.plan_arrived(3, plan_of(3, 300));
  auto d = h.decide(0.001);
  ASSERT_EQ(d.verdict, Verdict::solve);
  EXPECT_EQ(d.plans.at(1).object_poses[0](0), 30.0);
  EXPECT_EQ(d.plans.at(3).object_poses[0](0), 300.0);
  h.state_arrived(4, 0.1);
  h.plan_arrived(4, plan_of(3, 400));
  d = h.decide(0.101);
  ASSERT_EQ(d.verdict, Verdict::solve);
  EXPECT_EQ(d.plans.at(1).object_poses[0](0), 40.0);
  EXPECT_EQ(d.plans.at(3).object_poses[0](0), 400.0);
}

TEST(PlanHandoff, OnlyPlansOfLaterCyclesAreNoPlanYet) {
  // a plan ahead of every state (a forged one that the sample checker's window let through): at cycle 0
  // there is no plan of cycle 0 or older, so past the wait the robot holds still
  auto h = handoff();
  h.state_arrived(0, 0.0);
  h.plan_arrived(2, plan_of(1, 20));
  h.plan_arrived(2, plan_of(3, 20));
  EXPECT_EQ(h.decide(1.0).verdict, Verdict::wait);  // the first plans' wait
  const auto d = h.decide(30.1);
  EXPECT_EQ(d.verdict, Verdict::hold_still) << d.why;
  EXPECT_TRUE(d.plans.empty());
}

TEST(ObjectPlan, AShiftNeverReadsBeforeThePlansFirstPose) {
  const ObjectPlan p = plan_of(1, 0);
  const ObjectPlan shifted = p.shifted(-2);  // a caller's mistake: clamped, not read out of bounds
  ASSERT_EQ(shifted.object_poses.size(), p.object_poses.size());
  EXPECT_EQ(shifted.object_poses[0](0), 0.0);
  EXPECT_EQ(shifted.object_poses[3](0), 1.0);
}
