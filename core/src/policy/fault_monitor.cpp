#include "coop/policy/fault_monitor.hpp"

#include <cmath>
#include <cstdio>

namespace coop::policy {

namespace {
std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
}  // namespace

std::optional<std::string> FaultMonitor::arm(bool joints_read, const std::optional<ServoStatusReport>& status,
                                             const std::string& link_lost) {
  if (!link_lost.empty()) return "arm: serial link lost: " + link_lost;
  unread_ = joints_read ? 0 : unread_ + 1;
  if (unread_ >= s_.failed_reads_for_fault)
    return "arm: the joints' positions unread for " + std::to_string(unread_) + " periods";
  if (status) {
    if (!status->errors.empty()) return "arm: servo " + std::to_string(status->id) + ": " + status->errors;
    if (status->temperature_c >= s_.fault_temperature_c)
      return "arm: servo " + std::to_string(status->id) + ": " + fixed(status->temperature_c, 0) + " degC (limit " +
             fixed(s_.fault_temperature_c, 0) + ")";
  }
  return std::nullopt;
}

std::optional<std::string> FaultMonitor::base(bool replied, bool link_fault, bool rebooted, const std::string& link_lost) {
  if (!link_lost.empty()) return "base: serial link lost: " + link_lost;
  if (link_fault) return "base: the board stopped answering";
  if (replied && rebooted) return "base: the board rebooted";
  return std::nullopt;
}

std::optional<std::string> FaultMonitor::pose(double t, const std::string& body, bool tracked) {
  if (!tracked) return "mocap: body " + body + " not tracked";
  have_pose_ = true;
  pose_t_ = t;
  return std::nullopt;
}

std::optional<std::string> FaultMonitor::pose_age(double t, const std::string& body) const {
  if (have_pose_ && t - pose_t_ > s_.pose_timeout_s)
    return "mocap: no pose of body " + body + " for " + fixed(t - pose_t_, 2) + " s (limit " + fixed(s_.pose_timeout_s, 2) + ")";
  return std::nullopt;
}

}  // namespace coop::policy
