#pragma once
// Which device faults stop a robot (the actuator participant's policy, docs/devices.md "Safety on the Pi"), from what its
// drivers saw each period; no driver types and no clock of its own: the caller passes plain facts and the time.
// A fault is named once, in the words the Stop will carry ("arm: servo 3: overload").
//
// Rules: the arm's link lost; a controlled joint unread for `failed_reads_for_fault` periods in a row; a
// servo's error bits (any) or a temperature at or over `fault_temperature_c`; the base board's link lost, its
// replies missing (the driver's count), or a reboot; the own base untracked by the motion capture, or (on the
// real-time clock) no pose of it for `pose_timeout_s`.
#include <optional>
#include <string>

namespace coop::policy {

struct FaultSettings {
  int failed_reads_for_fault = 3;
  double fault_temperature_c = 60.0;
  double pose_timeout_s = 0.25;
};

struct ServoStatusReport {
  int id = 0;
  std::string errors;  ///< the error bits in words ("overload, overheating"); empty: none
  double temperature_c = 0.0;
};

class FaultMonitor {
 public:
  explicit FaultMonitor(FaultSettings settings) : s_(settings) {}
  /// One arm period: every joint's position read, a servo's status if one was read, the lost link's reason.
  std::optional<std::string> arm(bool joints_read, const std::optional<ServoStatusReport>& status, const std::string& link_lost);
  /// One base period: a reply came, the driver's link fault (missed replies), a reboot, the lost link's reason.
  std::optional<std::string> base(bool replied, bool link_fault, bool rebooted, const std::string& link_lost);
  /// The own base's body in a frame at t.
  std::optional<std::string> pose(double t, const std::string& body, bool tracked);
  /// The pose's age at t (real-time clock; none before the first pose).
  std::optional<std::string> pose_age(double t, const std::string& body) const;

 private:
  FaultSettings s_;
  int unread_ = 0;
  bool have_pose_ = false;
  double pose_t_ = 0.0;
};

}  // namespace coop::policy
