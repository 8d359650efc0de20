#pragma once
// When a participant running as a systemd service pings its watchdog (systemd.service(5), WatchdogSec=): systemd's
// WatchdogSec gives the interval (WATCHDOG_USEC); a ping is due at half of it, and only from a loop that turned
// since the last ping (a participant stuck in a solve or frozen goes silent and is restarted; one waiting on
// inputs is the lock-step timeout's and the lost-peer rule's to end). No clock of its own: the caller passes the time.
#include <optional>

namespace coop::policy {

class ServiceWatchdog {
 public:
  /// `interval_s` > 0: systemd's watchdog interval; none: no watchdog (pings never due).
  explicit ServiceWatchdog(std::optional<double> interval_s);
  bool enabled() const { return interval_s_.has_value(); }
  /// The loop made progress at `now_s` (a cycle completed, a sample handled).
  void progress(double now_s);
  /// Whether a ping should be sent now: progress since the last ping, and half the interval gone since it.
  /// Marks it sent when true.
  bool ping_due(double now_s);

 private:
  std::optional<double> interval_s_;
  double last_ping_s_ = -1e300;
  bool progressed_ = false;
};

}  // namespace coop::policy
