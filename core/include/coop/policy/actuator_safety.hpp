#pragma once
// The Pi-side safety of one robot (the actuator participant's policy; docs/devices.md, "Safety on the Pi"):
// what rates reach the drivers, given the commands, the e-stop and the faults.
// No transport and no clock of its own: the caller passes the time (s, any monotonic origin).
//
// Rules:
//  1. Nothing moves without a fresh command: before the first one, after a stale one, and after a re-arm the
//     output is zero until a command of a newer cycle than any taken arrives.
//  2. A command is rejected (counted, the reason returned) when its size is not the robot's, a value or its
//     expiry is not finite, or its cycle is not newer than the last taken (backwards or repeated).
//  3. A taken command is clamped to the rate limits and held until its expiry (policy::CommandHold); an
//     expired command, or one held for `watchdog_periods` periods without a successor (end_of_period), is
//     stale: the output goes to zero.
//  4. The output changes at most at the acceleration limits (a stop is a ramp: from the rate limits to zero
//     within the stopping time the defaults give, 2 sampling periods); an arm joint at its position limit
//     is not driven further out.
//  5. A controller's stop (a STOP-mode command) is taken whatever its cycle (it can only stop the robot): the
//     output goes to zero as for a stale command, until a command newer than any taken.
//  6. A Stop or a fault latches the e-stop (the reason kept): the output ramps to zero and every command is
//     rejected until rearm().
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "coop/policy/command_hold.hpp"

namespace coop::policy {

struct ActuatorLimits {
  Eigen::VectorXd rate_max;   ///< per joint: |u_j| <= rate_max_j (m/s for x_B, y_B; rad/s for the angles)
  Eigen::VectorXd accel_max;  ///< per joint: the output's rate of change (m/s^2, rad/s^2), > 0
  Eigen::VectorXd q_min, q_max;  ///< per joint position limits (+-inf where there is none)
  int watchdog_periods = 2;
};

class ActuatorSafety {
 public:
  enum class State { waiting, driving, stale, estop };
  /// Throws coop::Error when the limits' sizes disagree or a limit is not positive.
  explicit ActuatorSafety(ActuatorLimits limits);

  /// The command of `cycle` arrived at t. Empty: taken; else why not.
  std::string command(double t, std::uint32_t cycle, const Eigen::VectorXd& rates, double expiry_s);
  /// A controller's STOP-mode command of `cycle` at t (rule 5).
  void controller_stop(double t, std::uint32_t cycle);
  /// A Stop (or a fault) at t: the e-stop latches with `reason` (the first reason is kept).
  void latch(double t, const std::string& reason);
  /// An explicit re-arm: the latch clears; the output stays zero until a fresh command (rule 1).
  void rearm(double t);
  /// The watchdog at the end of the period of `cycle` (rule 3).
  void end_of_period(std::uint32_t cycle);
  /// The rates to send at t, with the measured joint positions q (rules 3-5).
  Eigen::VectorXd output(double t, const Eigen::VectorXd& q);

  State state() const { return state_; }
  /// Why the robot is stopped (the latch's reason, or why the command went stale); empty while driving.
  const std::string& reason() const { return reason_; }
  bool latched() const { return state_ == State::estop; }

  struct Counters {
    std::uint64_t taken = 0, rejected = 0, clamped = 0, stale = 0;
  };
  const Counters& counters() const { return counters_; }

 private:
  void go_stale(const std::string& why);
  ActuatorLimits limits_;
  CommandHold hold_;
  State state_ = State::waiting;
  std::string reason_;
  bool have_cycle_ = false;
  std::uint32_t last_cycle_ = 0;
  Eigen::VectorXd output_;
  double output_t_ = 0.0;
  bool started_ = false;
  Counters counters_;
};

std::string to_string(ActuatorSafety::State s);

}  // namespace coop::policy
