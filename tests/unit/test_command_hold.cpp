// The command hold's rules (command_hold.hpp), each on a fake clock and a fake plant that integrates the
// rates it is driven with: q += rates * dt per piece.
#include <gtest/gtest.h>

#include "coop/core/error.hpp"
#include "coop/policy/command_hold.hpp"

using coop::policy::CommandHold;
using Eigen::VectorXd;

namespace {

struct FakePlant {
  std::vector<VectorXd> q;
  std::vector<double> pieces;  // the length of every piece it was driven over
  explicit FakePlant(std::size_t robots, int dof = 2) : q(robots, VectorXd::Zero(dof)) {}
  CommandHold::Advance advance() {
    return [this](const std::vector<VectorXd>& rates, double dt) {
      for (std::size_t i = 0; i < q.size(); ++i) q[i] += rates[i] * dt;
      pieces.push_back(dt);
    };
  }
};

VectorXd v(double a, double b) { return (VectorXd(2) << a, b).finished(); }

}  // namespace

TEST(CommandHold, NothingMovesBeforeTheFirstCommand) {
  CommandHold hold({2, 2}, 3);
  FakePlant plant(2);
  hold.start(10.0);
  hold.advance_to(10.5, plant.advance());
  EXPECT_EQ(plant.q[0], v(0, 0));
  EXPECT_EQ(plant.q[1], v(0, 0));
  EXPECT_TRUE(std::isinf(hold.expires_at(0)));
}

TEST(CommandHold, ACommandTakesEffectWhenItArrivesAndIsHeldUntilItsSuccessor) {
  CommandHold hold({2}, 3);
  FakePlant plant(1);
  hold.start(0.0);
  hold.accept(0, v(1, 2), 0, 0.02, 0.15, plant.advance());  // arrives 20 ms into the period
  hold.accept(0, v(-1, 0), 1, 0.12, 0.15, plant.advance());
  hold.advance_to(0.2, plant.advance());
  // 0.1 s of (1, 2), then 0.08 s of (-1, 0)
  EXPECT_NEAR(plant.q[0](0), 0.1 - 0.08, 1e-12);
  EXPECT_NEAR(plant.q[0](1), 0.2, 1e-12);
  EXPECT_EQ(hold.expired_commands(), 0);
  EXPECT_EQ(hold.last_answered_cycle(0), 1u);
}

TEST(CommandHold, ACommandIsHeldNoLongerThanItsExpiry) {
  CommandHold hold({2}, 3);
  FakePlant plant(1);
  std::vector<std::pair<std::size_t, double>> expired;
  hold.on_expired = [&](std::size_t robot, double t) { expired.emplace_back(robot, t); };
  hold.start(0.0);
  hold.accept(0, v(1, -1), 0, 0.0, 0.15, plant.advance());
  hold.advance_to(1.0, plant.advance());  // never followed
  EXPECT_NEAR(plant.q[0](0), 0.15, 1e-12);
  EXPECT_NEAR(plant.q[0](1), -0.15, 1e-12);
  ASSERT_EQ(expired.size(), 1u);
  EXPECT_EQ(expired[0].first, 0u);
  EXPECT_DOUBLE_EQ(expired[0].second, 0.15);
  EXPECT_EQ(hold.expired_commands(), 1);
  EXPECT_EQ(hold.rates()[0], v(0, 0));
}

TEST(CommandHold, ACommandArrivingExactlyAtTheExpiryReplacesTheExpiredOne) {
  CommandHold hold({2}, 3);
  FakePlant plant(1);
  hold.start(0.0);
  hold.accept(0, v(1, 0), 0, 0.0, 0.15, plant.advance());
  hold.accept(0, v(0, 1), 1, 0.15, 0.15, plant.advance());  // at the expiry instant
  EXPECT_EQ(hold.expired_commands(), 1);  // the held one expired first (rule 1)
  hold.advance_to(0.25, plant.advance());
  EXPECT_NEAR(plant.q[0](0), 0.15, 1e-12);
  EXPECT_NEAR(plant.q[0](1), 0.10, 1e-12);  // the new one is in effect from 0.15 s
  EXPECT_DOUBLE_EQ(hold.expires_at(0), 0.30);
}

TEST(CommandHold, ACommandJustBeforeItsPredecessorsExpiryDoesNotCountAsExpired) {
  CommandHold hold({2}, 3);
  FakePlant plant(1);
  hold.start(0.0);
  hold.accept(0, v(1, 0), 0, 0.0, 0.15, plant.advance());
  hold.accept(0, v(2, 0), 1, 0.1499, 0.15, plant.advance());
  hold.advance_to(0.2, plant.advance());
  EXPECT_EQ(hold.expired_commands(), 0);
  EXPECT_NEAR(plant.q[0](0), 0.1499 + 2 * (0.2 - 0.1499), 1e-12);
}

TEST(CommandHold, ExpiriesOfSeveralRobotsAreDrivenInTimeOrder) {
  CommandHold hold({2, 2}, 3);
  FakePlant plant(2);
  hold.start(0.0);
  hold.accept(1, v(1, 0), 0, 0.0, 0.10, plant.advance());
  hold.accept(0, v(1, 0), 0, 0.0, 0.05, plant.advance());
  hold.advance_to(0.2, plant.advance());
  EXPECT_NEAR(plant.q[0](0), 0.05, 1e-12);
  EXPECT_NEAR(plant.q[1](0), 0.10, 1e-12);
  // pieces: [0, 0.05) both, [0.05, 0.1) robot 1, [0.1, 0.2) none
  ASSERT_EQ(plant.pieces.size(), 3u);
  EXPECT_NEAR(plant.pieces[0], 0.05, 1e-12);
  EXPECT_NEAR(plant.pieces[1], 0.05, 1e-12);
  EXPECT_NEAR(plant.pieces[2], 0.10, 1e-12);
}

TEST(CommandHold, TheWatchdogStopsARobotThatHeldOneCommandForThreePeriods) {
  CommandHold hold({2, 2}, 3);
  FakePlant plant(2);
  hold.start(0.0);
  const double h = 0.1, expiry = 10.0;  // long commands: only the watchdog stops them
  hold.accept(0, v(1, 0), 0, 0.0, expiry, plant.advance());
  hold.accept(1, v(1, 0), 0, 0.0, expiry, plant.advance());
  std::vector<std::size_t> stopped;
  for (std::uint32_t k = 0; k < 10 && stopped.empty(); ++k) {
    if (k > 0) hold.accept(1, v(1, 0), k, k * h, expiry, plant.advance());  // robot 1 answers every cycle
    hold.advance_to((k + 1) * h, plant.advance());
    stopped = hold.watchdog(k, std::nullopt);
    if (!stopped.empty()) {
      EXPECT_EQ(k, 2u);  // cycles 1 and 2 unanswered: it held cycle 0's command for 3 periods
    }
  }
  ASSERT_EQ(stopped, std::vector<std::size_t>{0});
  hold.advance_to(1.0, plant.advance());
  EXPECT_NEAR(plant.q[0](0), 0.3, 1e-12);  // exactly 3 periods
  EXPECT_EQ(hold.rates()[0], v(0, 0));
  EXPECT_EQ(hold.rates()[1], v(1, 0));
  // a fresh command moves it again
  hold.accept(0, v(0, 1), 10, 1.0, expiry, plant.advance());
  EXPECT_EQ(hold.rates()[0], v(0, 1));
}

TEST(CommandHold, TwoRobotsThatMissTogetherAreBothStopped) {
  // a stalled host: both streams go quiet at once; the transport's deadline notification names only one
  CommandHold hold({2, 2}, 3);
  FakePlant plant(2);
  hold.start(0.0);
  hold.accept(0, v(1, 0), 0, 0.0, 10.0, plant.advance());
  hold.accept(1, v(0, 1), 0, 0.0, 10.0, plant.advance());
  hold.advance_to(0.1, plant.advance());
  EXPECT_TRUE(hold.watchdog(0, std::nullopt).empty());
  hold.advance_to(0.2, plant.advance());
  EXPECT_TRUE(hold.watchdog(1, std::nullopt).empty());
  hold.advance_to(0.3, plant.advance());
  EXPECT_EQ(hold.watchdog(2, std::size_t{1}), (std::vector<std::size_t>{0, 1}));
}

TEST(CommandHold, TheDeadlineStopsTheRobotItNamesOnceItMissedACycle) {
  CommandHold hold({2, 2}, 3);
  FakePlant plant(2);
  hold.start(0.0);
  hold.accept(0, v(1, 0), 0, 0.0, 10.0, plant.advance());
  hold.accept(1, v(1, 0), 0, 0.0, 10.0, plant.advance());
  hold.advance_to(0.1, plant.advance());
  // named at cycle 0, which both answered: nobody is stopped (the deadline's clock also ran through start-up)
  EXPECT_TRUE(hold.watchdog(0, std::size_t{0}).empty());
  hold.accept(1, v(1, 0), 1, 0.1, 10.0, plant.advance());
  hold.advance_to(0.2, plant.advance());
  EXPECT_EQ(hold.watchdog(1, std::size_t{0}), std::vector<std::size_t>{0});  // robot 0 missed cycle 1
}

TEST(CommandHold, RefusesACommandOfTheWrongSize) {
  CommandHold hold({2}, 3);
  FakePlant plant(1);
  EXPECT_THROW(hold.accept(0, VectorXd::Zero(3), 0, 0.0, 0.1, plant.advance()), coop::Error);
  EXPECT_THROW(CommandHold({2}, 1), coop::Error);
}

// Rule 5: with a stop input (the dynamic model's braking), a robot without a command is driven with it,
// evaluated from the plant's state at the start of every piece; and a held zero command is motion the
// watchdog stops (a zero acceleration would let the robot run on).
TEST(CommandHold, WithAStopInputARobotWithoutACommandIsDrivenWithItAtEveryPiece) {
  CommandHold hold({2, 2}, 3);
  FakePlant plant(2);
  hold.stop_input = [&](std::size_t i) { return VectorXd(-10.0 * plant.q[i]); };
  hold.start(0.0);
  hold.advance_to(0.1, plant.advance());
  EXPECT_EQ(plant.q[0], v(0, 0)) << "at rest, the stop input is zero";
  hold.accept(0, v(1, 0), 1, 0.1, 0.15, plant.advance());
  EXPECT_TRUE(hold.holding(0));
  EXPECT_FALSE(hold.holding(1));
  hold.advance_to(0.2, plant.advance());
  EXPECT_NEAR(plant.q[0](0), 0.1, 1e-12);
  // expires at 0.25: to 0.25 at 1, then braking from q = 0.15: -1.5 over 0.05 s
  hold.advance_to(0.3, plant.advance());
  EXPECT_NEAR(plant.q[0](0), 0.15 - 1.5 * 0.05, 1e-12);
  EXPECT_FALSE(hold.holding(0));
  EXPECT_EQ(hold.expired_commands(), 1);
  // re-evaluated at the next piece: from q = 0.075, -0.75 over 0.1 s
  hold.advance_to(0.4, plant.advance());
  EXPECT_NEAR(plant.q[0](0), 0.075 - 0.75 * 0.1, 1e-12);
  // a held zero command: the watchdog stops it after 3 periods (without a stop input it would not: at rest)
  hold.accept(1, v(0, 0), 1, 0.4, 10.0, plant.advance());
  EXPECT_TRUE(hold.watchdog(2, std::nullopt).empty());
  EXPECT_EQ(hold.watchdog(3, std::nullopt), std::vector<std::size_t>{1});
  EXPECT_FALSE(hold.holding(1));
}
