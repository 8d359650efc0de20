// The actuator's safety rules (actuator_safety.hpp), each on a fake clock: the output a robot's drivers
// would be sent, against numbers worked by hand. Robot: 2 joints, rate limits 0.2 m/s and 0.7 rad/s,
// acceleration limits 1 m/s^2 and 3.5 rad/s^2 (a stop from the limits takes 0.2 s = 2 periods of 0.1 s).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "coop/core/error.hpp"
#include "coop/policy/actuator_safety.hpp"
#include "coop/policy/fault_monitor.hpp"

using coop::policy::ActuatorLimits;
using coop::policy::ActuatorSafety;
using Eigen::VectorXd;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPeriod = 0.1;

VectorXd v(double a, double b) { return (VectorXd(2) << a, b).finished(); }

ActuatorLimits limits() {
  ActuatorLimits l;
  l.rate_max = v(0.2, 0.7);
  l.accel_max = v(1.0, 3.5);
  l.q_min = v(-kInf, -1.0);
  l.q_max = v(kInf, 1.0);
  l.watchdog_periods = 3;
  return l;
}

const VectorXd kZero = VectorXd::Zero(2);

// Steps the output from t0 to t1 in 1 ms ticks (a driver loop), returns the last.
VectorXd run(ActuatorSafety& s, double t0, double t1, const VectorXd& q = kZero) {
  VectorXd out = s.output(t0, q);
  const long ticks = std::lround((t1 - t0) / 1e-3);
  for (long i = 1; i <= ticks; ++i) out = s.output(t0 + (t1 - t0) * static_cast<double>(i) / static_cast<double>(ticks), q);
  return out;
}

}  // namespace

TEST(ActuatorSafety, NothingMovesBeforeTheFirstCommand) {
  ActuatorSafety s(limits());
  EXPECT_EQ(run(s, 0.0, 1.0), kZero);
  EXPECT_EQ(s.state(), ActuatorSafety::State::waiting);
}

TEST(ActuatorSafety, ACommandIsClampedAndReachedAtTheAccelerationLimit) {
  ActuatorSafety s(limits());
  EXPECT_EQ(s.command(0.0, 1, v(0.5, -0.35), 10.0), "");
  EXPECT_EQ(s.counters().clamped, 1u);
  // 0.2 m/s at 1 m/s^2: 0.05 after 50 ms; -0.35 rad/s at 3.5 rad/s^2: reached after 0.1 s
  EXPECT_NEAR(run(s, 0.0, 0.05)(0), 0.05, 1e-9);
  const VectorXd out = run(s, 0.05, 0.3);
  EXPECT_NEAR(out(0), 0.2, 1e-12);
  EXPECT_NEAR(out(1), -0.35, 1e-12);
  EXPECT_EQ(s.state(), ActuatorSafety::State::driving);
}

TEST(ActuatorSafety, AnExpiredCommandStopsTheRobotWithinTwoPeriods) {
  ActuatorSafety s(limits());
  s.command(0.0, 1, v(0.2, 0.7), 1.5 * kPeriod);
  EXPECT_NEAR(run(s, 0.0, 0.149)(0), 0.149, 1e-9);  // still ramping up when it expires at 0.15 s
  EXPECT_EQ(run(s, 0.149, 0.15 + 2 * kPeriod), kZero);
  EXPECT_EQ(s.state(), ActuatorSafety::State::stale);
  EXPECT_EQ(s.reason(), "the command expired before the next one came");
  // from the full rate limits (held long enough to reach them), zero 2 periods after the expiry too
  ActuatorSafety full(limits());
  full.command(0.0, 1, v(0.2, 0.7), 1.0);
  EXPECT_EQ(run(full, 0.0, 0.9), v(0.2, 0.7));
  EXPECT_GT(run(full, 0.9, 1.0 + 2 * kPeriod - 0.01).norm(), 0.0);
  EXPECT_EQ(run(full, 1.19, 1.0 + 2 * kPeriod), kZero);
}

TEST(ActuatorSafety, AFreshCommandResumesAfterAStaleOne) {
  ActuatorSafety s(limits());
  s.command(0.0, 1, v(0.1, 0), 0.15);
  run(s, 0.0, 0.5);
  EXPECT_EQ(s.state(), ActuatorSafety::State::stale);
  EXPECT_EQ(s.command(0.5, 6, v(0.1, 0), 0.15), "");
  EXPECT_NEAR(run(s, 0.5, 0.6)(0), 0.1, 1e-12);
}

TEST(ActuatorSafety, BackwardsRepeatedAndMalformedCommandsAreRejected) {
  ActuatorSafety s(limits());
  EXPECT_EQ(s.command(0.0, 5, v(0.1, 0), 0.15), "");
  EXPECT_EQ(s.command(0.01, 5, v(0.2, 0), 0.15), "cycle 5 is not newer than the last taken, 5");
  EXPECT_EQ(s.command(0.01, 4, v(0.2, 0), 0.15), "cycle 4 is not newer than the last taken, 5");
  EXPECT_EQ(s.command(0.01, 6, v(std::nan(""), 0), 0.15), "the command holds a value that is not finite");
  EXPECT_EQ(s.command(0.01, 6, VectorXd::Zero(3), 0.15), "the command has 3 values, the robot 2 joints");
  EXPECT_EQ(s.command(0.01, 6, v(0.1, 0), kInf), "the command's expiry is not a finite time >= 0");
  EXPECT_EQ(s.counters().rejected, 5u);
  EXPECT_NEAR(run(s, 0.0, 0.14)(0), 0.1, 1e-12);  // the first one still drives
}

TEST(ActuatorSafety, AControllersStopIsTakenWhateverItsCycle) {
  ActuatorSafety s(limits());
  s.command(0.0, 7, v(0.2, 0.7), 10.0);
  run(s, 0.0, 0.5);
  s.controller_stop(0.5, 7);  // the same cycle: a controller ending the run
  EXPECT_EQ(s.state(), ActuatorSafety::State::stale);
  EXPECT_EQ(s.reason(), "the controller sent a stop");
  EXPECT_EQ(s.counters().rejected, 0u);
  EXPECT_EQ(run(s, 0.5, 0.7), kZero);
  EXPECT_NE(s.command(0.7, 7, v(0.1, 0), 10.0), "");  // moves again only on a newer cycle
  EXPECT_EQ(s.command(0.7, 8, v(0.1, 0), 10.0), "");
}

TEST(ActuatorSafety, TheWatchdogStopsACommandHeldTooLong) {
  ActuatorSafety s(limits());
  s.command(0.0, 1, v(0.1, 0), 10.0);  // a long expiry: only the watchdog stops it
  run(s, 0.0, 0.1);
  s.end_of_period(1);
  s.end_of_period(2);
  EXPECT_EQ(s.state(), ActuatorSafety::State::driving);
  s.end_of_period(3);  // cycles 2 and 3 unanswered: held for 3 periods
  EXPECT_EQ(s.state(), ActuatorSafety::State::stale);
  EXPECT_EQ(s.reason(), "no new command for 3 periods");
  EXPECT_EQ(run(s, 0.1, 0.3), kZero);
}

TEST(ActuatorSafety, AStopLatchesUntilAnExplicitRearmAndAFreshCommand) {
  ActuatorSafety s(limits());
  s.command(0.0, 1, v(0.2, 0.7), 10.0);
  run(s, 0.0, 0.5);
  s.latch(0.5, "agent-2 stopped the team: solver failed");
  s.latch(0.5, "a second reason");
  EXPECT_EQ(s.reason(), "agent-2 stopped the team: solver failed");
  EXPECT_EQ(run(s, 0.5, 0.7), kZero);
  EXPECT_EQ(s.command(0.7, 2, v(0.1, 0), 10.0), "the e-stop is latched (agent-2 stopped the team: solver failed)");
  s.rearm(1.0);
  EXPECT_EQ(s.state(), ActuatorSafety::State::waiting);
  EXPECT_EQ(run(s, 1.0, 1.5), kZero);  // re-armed, still nothing without a command
  EXPECT_NE(s.command(1.5, 1, v(0.1, 0), 10.0), "");  // not a fresh one
  EXPECT_EQ(s.command(1.5, 3, v(0.1, 0), 10.0), "");
  EXPECT_NEAR(run(s, 1.5, 1.7)(0), 0.1, 1e-12);
}

TEST(ActuatorSafety, AJointAtItsLimitIsNotDrivenFurtherOut) {
  ActuatorSafety s(limits());
  s.command(0.0, 1, v(0, 0.5), 10.0);
  EXPECT_EQ(run(s, 0.0, 0.5, v(0, 1.0)), kZero);
  s.command(0.5, 2, v(0, -0.5), 10.0);
  EXPECT_NEAR(run(s, 0.5, 0.8, v(0, 1.0))(1), -0.5, 1e-12);  // back in is allowed
}

TEST(ActuatorSafety, LimitsThatDisagreeAreRefused) {
  ActuatorLimits l = limits();
  l.accel_max = VectorXd::Ones(3);
  EXPECT_THROW(ActuatorSafety{l}, coop::Error);
  l = limits();
  l.rate_max(0) = 0;
  EXPECT_THROW(ActuatorSafety{l}, coop::Error);
}

// ------------------------------------------------------------------------------------------ FaultMonitor

using coop::policy::FaultMonitor;
using coop::policy::FaultSettings;
using coop::policy::ServoStatusReport;

TEST(FaultMonitor, NamesEachDeviceFault) {
  FaultMonitor m{FaultSettings{}};
  EXPECT_EQ(m.arm(true, std::nullopt, ""), std::nullopt);
  EXPECT_EQ(m.arm(true, ServoStatusReport{3, "", 45.0}, ""), std::nullopt);
  EXPECT_EQ(m.arm(true, ServoStatusReport{3, "overload", 45.0}, ""), "arm: servo 3: overload");
  EXPECT_EQ(m.arm(true, ServoStatusReport{2, "", 61.0}, ""), "arm: servo 2: 61 degC (limit 60)");
  EXPECT_EQ(m.arm(true, std::nullopt, "/dev/pts/3: the device is gone"), "arm: serial link lost: /dev/pts/3: the device is gone");
  EXPECT_EQ(m.base(true, false, false, ""), std::nullopt);
  EXPECT_EQ(m.base(true, false, true, ""), "base: the board rebooted");
  EXPECT_EQ(m.base(false, true, false, ""), "base: the board stopped answering");
  EXPECT_EQ(m.base(false, false, false, "gone"), "base: serial link lost: gone");
}

TEST(FaultMonitor, ThreeUnreadPeriodsInARowAreAFault) {
  FaultMonitor m{FaultSettings{}};
  EXPECT_EQ(m.arm(false, std::nullopt, ""), std::nullopt);
  EXPECT_EQ(m.arm(false, std::nullopt, ""), std::nullopt);
  EXPECT_EQ(m.arm(true, std::nullopt, ""), std::nullopt);  // the count starts again
  EXPECT_EQ(m.arm(false, std::nullopt, ""), std::nullopt);
  EXPECT_EQ(m.arm(false, std::nullopt, ""), std::nullopt);
  EXPECT_EQ(m.arm(false, std::nullopt, ""), "arm: the joints' positions unread for 3 periods");
}

TEST(FaultMonitor, AnUntrackedOrOldPoseIsAFault) {
  FaultMonitor m{FaultSettings{}};
  EXPECT_EQ(m.pose_age(5.0, "base-1"), std::nullopt);  // no pose yet: the start is not a fault
  EXPECT_EQ(m.pose(1.0, "base-1", true), std::nullopt);
  EXPECT_EQ(m.pose_age(1.2, "base-1"), std::nullopt);  // the frame of the next period lost: no fault
  EXPECT_EQ(m.pose_age(1.24, "base-1"), std::nullopt);
  EXPECT_EQ(m.pose_age(1.3, "base-1"), "mocap: no pose of body base-1 for 0.30 s (limit 0.25)");
  EXPECT_EQ(m.pose(1.2, "base-1", false), "mocap: body base-1 not tracked");
}
