#pragma once
// The service manager's notification protocol (sd_notify(3)), for a participant run as a systemd unit with
// Type=notify: READY=1 once it is matched and running, WATCHDOG=1 from its loop (WatchdogSec), STATUS= lines,
// STOPPING=1. Datagrams to $NOTIFY_SOCKET (a path, or an abstract socket when it starts with '@'); without
// it (a run under `coop run`, a test) every call does nothing. The watchdog interval comes from
// $WATCHDOG_USEC when $WATCHDOG_PID is unset or names this process.
#include <optional>
#include <string>

namespace coop::service {

class SystemdNotifier {
 public:
  /// From the environment. Throws coop::Error for a NOTIFY_SOCKET or WATCHDOG_USEC that is malformed.
  static SystemdNotifier from_environment();
  SystemdNotifier() = default;
  SystemdNotifier(std::string socket_path, std::optional<double> watchdog_interval_s);

  bool enabled() const { return !socket_.empty(); }
  std::optional<double> watchdog_interval_s() const { return watchdog_s_; }

  /// Each sends one datagram; false when it could not be sent (the reason in `last_error()`). Never throws.
  bool ready(const std::string& status);
  bool watchdog();
  /// While starting (before READY): the service manager waits `seconds` more for the next message (a live
  /// start that waits for its peers keeps extending; a frozen one runs into TimeoutStartSec).
  bool extend_start_timeout(double seconds);
  bool status(const std::string& status);
  bool stopping(const std::string& status);
  const std::string& last_error() const { return error_; }

 private:
  bool send(const std::string& message);
  std::string socket_;
  std::optional<double> watchdog_s_;
  std::string error_;
};

}  // namespace coop::service
