// policy::ServiceWatchdog on a fake clock: a ping at half of systemd's interval, only after progress.
#include <gtest/gtest.h>

#include "coop/core/error.hpp"
#include "coop/policy/service_watchdog.hpp"

using coop::policy::ServiceWatchdog;

TEST(ServiceWatchdog, PingsAtHalfTheIntervalWhileTheLoopProgresses) {
  ServiceWatchdog w(2.0);  // WatchdogSec=2
  w.progress(0.0);
  EXPECT_TRUE(w.ping_due(0.0)) << "the first ping right away";
  w.progress(0.1);
  EXPECT_FALSE(w.ping_due(0.5));
  EXPECT_FALSE(w.ping_due(0.99));
  EXPECT_TRUE(w.ping_due(1.0));
  EXPECT_FALSE(w.ping_due(1.0)) << "once";
}

TEST(ServiceWatchdog, ALoopThatMadeNoProgressGoesSilent) {
  ServiceWatchdog w(2.0);
  w.progress(0.0);
  ASSERT_TRUE(w.ping_due(0.0));
  for (double t = 1.0; t < 10.0; t += 0.5) EXPECT_FALSE(w.ping_due(t)) << "stuck at " << t << " s: systemd restarts it";
  w.progress(10.0);
  EXPECT_TRUE(w.ping_due(10.0));
}

TEST(ServiceWatchdog, WithoutAnIntervalNothingIsDueAndABadOneIsRefused) {
  ServiceWatchdog none(std::nullopt);
  none.progress(0.0);
  EXPECT_FALSE(none.enabled());
  EXPECT_FALSE(none.ping_due(100.0));
  EXPECT_THROW(ServiceWatchdog(0.0), coop::Error);
  EXPECT_THROW(ServiceWatchdog(-1.0), coop::Error);
}
