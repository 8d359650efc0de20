// CommandLatency on a fake clock: the median of the last cycles' times from a state's arrival to its command.
#include "coop/policy/command_latency.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "coop/core/error.hpp"

using coop::policy::CommandLatency;

namespace {
constexpr double kRoundOff = 1e-12;  // differences of times around 10 s
}  // namespace

TEST(CommandLatency, IsTheMedianOfTheLastCycles) {
  CommandLatency latency(5, 0.05);
  EXPECT_EQ(latency.estimate_s(), 0.0);  // nothing measured yet: plan as the lock-step clock
  const double cycles[] = {0.001, 0.003, 0.0015, 0.040, 0.002};  // one slow cycle among quick ones
  double t = 10.0;
  for (double c : cycles) {
    latency.record(t, t + c);
    t += 0.1;
  }
  EXPECT_NEAR(latency.estimate_s(), 0.002, kRoundOff);  // the slow one does not move it
  for (int i = 0; i < 3; ++i) {  // the window keeps the newest 5: three slow cycles make the median slow
    latency.record(t, t + 0.010);
    t += 0.1;
  }
  EXPECT_NEAR(latency.estimate_s(), 0.010, kRoundOff);
}

TEST(CommandLatency, IsBoundedAndIgnoresASendBeforeItsArrival) {
  CommandLatency latency(4, 0.02);
  latency.record(2.0, 1.5);  // not one cycle's times
  EXPECT_EQ(latency.estimate_s(), 0.0);
  latency.record(3.0, 3.5);  // a stall: counted as the bound
  EXPECT_NEAR(latency.estimate_s(), 0.02, kRoundOff);
  latency.record(4.0, 4.001);  // an even window: the mean of the middle two
  EXPECT_NEAR(latency.estimate_s(), 0.5 * (0.001 + 0.02), kRoundOff);
  latency.record(5.0, std::nan(""));  // no time: ignored
  EXPECT_NEAR(latency.estimate_s(), 0.5 * (0.001 + 0.02), kRoundOff);
}

TEST(CommandLatency, RefusesAnEmptyWindowAndANonPositiveBound) {
  EXPECT_THROW(CommandLatency(0, 0.01), coop::Error);
  EXPECT_THROW(CommandLatency(3, 0.0), coop::Error);
  EXPECT_THROW(CommandLatency(3, std::nan("")), coop::Error);
}
