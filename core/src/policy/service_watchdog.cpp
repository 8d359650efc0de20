#include "coop/policy/service_watchdog.hpp"

#include <cmath>

#include "coop/core/error.hpp"

namespace coop::policy {

ServiceWatchdog::ServiceWatchdog(std::optional<double> interval_s) : interval_s_(interval_s) {
  if (interval_s_ && !(std::isfinite(*interval_s_) && *interval_s_ > 0.0))
    throw Error("ServiceWatchdog: the watchdog interval must be a positive number of seconds");
}

void ServiceWatchdog::progress(double) { progressed_ = true; }

bool ServiceWatchdog::ping_due(double now_s) {
  if (!interval_s_ || !progressed_ || now_s - last_ping_s_ < 0.5 * *interval_s_) return false;
  last_ping_s_ = now_s;
  progressed_ = false;
  return true;
}

}  // namespace coop::policy
