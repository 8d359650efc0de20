#pragma once
// The zero-order hold of velocity commands on the real-time clock, with each command's expiry and the
// watchdog, for a team of robots (the simulated plant) or one robot (an actuator participant). No transport
// and no clock of its own: the caller passes the time (s, any monotonic origin) and the plant to drive.
//
// Rules (docs/architecture.md, "Policies"):
//  1. A command takes effect when it arrives and is held until its successor arrives or it expires, whichever
//     comes first; an expired command is zero from its expiry on (a command arriving exactly at the expiry of
//     the one held replaces it; the held one has expired first).
//  2. Between events (arrivals, expiries) the plant is driven piecewise, in time order, with the commands in
//     effect: advance(rates, dt) for each piece of positive length.
//  3. Watchdog, at the end of each period: a robot that answered none of the last `watchdog_periods` - 1
//     cycles (it has held one command for `watchdog_periods` periods) is stopped; so is one the transport's
//     deadline names that did not answer this cycle. A stopped robot moves again only on a fresh command.
//  4. Nothing moves before its first command: every robot starts at zero.
//  5. A robot that holds no command (before its first, after an expiry, stopped by the watchdog) is driven with
//     its stop input: zero (joint rates), or `stop_input` when set, evaluated at the start of every piece (the
//     dynamic model's braking: a zero acceleration would let the robot run on). With a stop input every held
//     command is motion, a zero one too, and the watchdog stops it.
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace coop::policy {

class CommandHold {
 public:
  using Advance = std::function<void(const std::vector<Eigen::VectorXd>& rates, double dt_s)>;

  /// One robot per entry of `dofs` (its number of joints); the watchdog stops a robot that has held one
  /// command for `watchdog_periods` periods.
  explicit CommandHold(const std::vector<int>& dofs, int watchdog_periods);

  /// The hold's time starts at `t` (nothing is driven before).
  void start(double t);
  /// The command of cycle `cycle` for robot `robot` arrived at `t` (>= now()): the plant is driven to `t`, then
  /// the command is held until `t + expiry_s`.
  void accept(std::size_t robot, const Eigen::VectorXd& rates, std::uint32_t cycle, double t, double expiry_s,
              const Advance& advance);
  /// Drives the plant to `t`, expiring commands on the way (rule 1-2).
  void advance_to(double t, const Advance& advance);
  /// The watchdog at the end of the period of cycle `cycle` (rule 3). `deadline_named`: the robot the
  /// transport's deadline notification names, if any. Returns the robots it stopped now.
  std::vector<std::size_t> watchdog(std::uint32_t cycle, std::optional<std::size_t> deadline_named);

  double now() const { return now_; }
  /// The commands in effect now.
  const std::vector<Eigen::VectorXd>& rates() const { return rates_; }
  /// When robot's command expires (+inf when it holds zero).
  double expires_at(std::size_t robot) const;
  /// Commands that expired before their successors came, since construction.
  int expired_commands() const { return expired_; }
  /// The newest cycle robot answered (0 before its first command).
  std::uint32_t last_answered_cycle(std::size_t robot) const { return last_cycle_.at(robot); }
  /// Called for each command that expires (robot, the time it expired), e.g. to log it.
  std::function<void(std::size_t robot, double t)> on_expired;
  /// Rule 5: what a robot without a command is driven with, from the plant's present state (unset: zero).
  std::function<Eigen::VectorXd(std::size_t robot)> stop_input;
  /// Whether robot holds a command now (false before its first, after its expiry, after the watchdog).
  bool holding(std::size_t robot) const { return holding_.at(robot); }

 private:
  void expire_until(double t, const Advance& advance);
  void drive_to(double t, const Advance& advance);
  void release(std::size_t robot);  // it holds no command from now on
  bool moving(std::size_t robot) const;
  std::vector<Eigen::VectorXd> rates_;
  std::vector<bool> holding_;
  std::vector<double> until_;
  std::vector<std::uint32_t> last_cycle_;
  int watchdog_periods_;
  double now_ = 0.0;
  int expired_ = 0;
};

}  // namespace coop::policy
