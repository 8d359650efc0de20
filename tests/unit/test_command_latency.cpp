// CommandLatency on a fake clock: the wait since the state's arrival plus the median step.
#include "coop/policy/command_latency.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "coop/core/error.hpp"

using coop::policy::CommandLatency;

namespace {
constexpr double kRoundOff = 1e-12;  // differences of times around 10 s
}  // namespace

TEST(CommandLatency, IsTheWaitSinceTheArrivalPlusTheMedianStep) {
  CommandLatency latency(5, 0.05);
  EXPECT_EQ(latency.after(1.0, 1.0), 0.0);                   // no step yet, no wait: the lock-step clock's 0
  EXPECT_NEAR(latency.after(1.0, 1.002), 0.002, kRoundOff);  // the wait alone
  const double steps[] = {0.001, 0.003, 0.0015, 0.040, 0.002};  // one slow step among quick ones
  double t = 10.0;
  for (double s : steps) {
    latency.step_started(t);
    latency.command_sent(t + s);
    t += 0.1;
  }
  EXPECT_NEAR(latency.step_s(), 0.002, kRoundOff);  // the median: the slow one does not move it
  // a follower: its state came at 20.000, its step starts at 20.005 (the leader's plan came then)
  EXPECT_NEAR(latency.after(20.000, 20.005), 0.007, kRoundOff);
  EXPECT_NEAR(latency.after(20.006, 20.005), 0.002, kRoundOff);  // an arrival after now: no wait
  for (int i = 0; i < 3; ++i) {  // the window keeps the newest 5: three slow steps make the median slow
    latency.step_started(t);
    latency.command_sent(t + 0.010);
    t += 0.1;
  }
  EXPECT_NEAR(latency.step_s(), 0.010, kRoundOff);
}

TEST(CommandLatency, IsBoundedAndIgnoresSendsWithoutAStep) {
  CommandLatency latency(4, 0.02);
  latency.command_sent(1.0);  // no step started: ignored
  EXPECT_EQ(latency.step_s(), 0.0);
  latency.step_started(2.0);
  latency.command_sent(1.5);  // before the step's start: ignored
  latency.command_sent(std::nan(""));
  EXPECT_EQ(latency.step_s(), 0.0);
  latency.step_started(3.0);
  latency.command_sent(3.5);  // a stall: counted as the bound
  EXPECT_NEAR(latency.step_s(), 0.02, kRoundOff);
  EXPECT_NEAR(latency.after(0.0, 4.0), 0.02, kRoundOff);  // an input older than the bound
  latency.step_started(4.0);
  latency.command_sent(4.001);  // an even window: the mean of the middle two
  EXPECT_NEAR(latency.step_s(), 0.5 * (0.001 + 0.02), kRoundOff);
  latency.command_sent(4.002);  // a second send of the same step: ignored
  EXPECT_NEAR(latency.step_s(), 0.5 * (0.001 + 0.02), kRoundOff);
}

TEST(CommandLatency, RefusesAnEmptyWindowAndANonPositiveBound) {
  EXPECT_THROW(CommandLatency(0, 0.01), coop::Error);
  EXPECT_THROW(CommandLatency(3, 0.0), coop::Error);
  EXPECT_THROW(CommandLatency(3, std::nan("")), coop::Error);
}
