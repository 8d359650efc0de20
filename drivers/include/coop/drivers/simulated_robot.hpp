#pragma once
// One robot's simulated hardware for a run through the devices: its ArbotiX + servo chain and its base board
// (as its robot configuration describes them: servo IDs, models, directions, zeros, wheel geometry and signs),
// each on a pty linked at the configured device path (or, for a device "tcp://HOST:PORT", behind that TCP
// port on every interface: SimulatedSerialDevice), and the robot's true pose in the world, moved by what
// the devices do: the joints are the servos' positions, the base integrates the wheels' speeds (mecanum
// forward kinematics, rotated to the world at the base's yaw, 1 ms steps). Free-running (real-time clock):
// each device moves on its own thread on the wall clock. Stepped (lock-step clock): nothing moves until
// advance(dt). Faults: a servo's error bits, an absent servo, the arm's cable pulled, the base board's reboot.
#include <array>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "coop/drivers/simulated_serial_device.hpp"
#include "coop/drivers/robot_config.hpp"
#include "coop/drivers/sim_arbotix.hpp"
#include "coop/drivers/sim_base_board.hpp"

namespace coop::drivers {

class SimulatedRobot {
 public:
  /// `q0` = [x_B, y_B, psi_B, alpha_1..] (SI). Creates the ptys and links them at the configured device paths
  /// (replacing what is there), or listens on the devices' TCP ports. Throws coop::Error when a path cannot be
  /// linked, a port cannot be had, or q0 does not fit the robot.
  SimulatedRobot(const RobotConfig& config, const std::vector<double>& q0, bool free_running);
  ~SimulatedRobot();
  SimulatedRobot(const SimulatedRobot&) = delete;
  SimulatedRobot& operator=(const SimulatedRobot&) = delete;

  int agent_id() const { return config_.agent_id; }
  /// The true state [x_B, y_B, psi_B, alpha_1..]: the servos' (continuous) positions as joint angles.
  std::vector<double> state();
  /// The world rates now: the base's from its wheels, the joints' from the servos' present speeds.
  std::vector<double> rates();
  /// At rest: the base under 1 mm/s and 0.01 rad/s, every joint under 0.01 rad/s (`rates` as rates() gives them).
  static bool at_rest(const std::vector<double>& rates);
  /// Stepped mode: every device moves dt_s on.
  void advance(double dt_s);

  /// The robot's clock (s): free-running, the steady clock; stepped, the time advance() has moved it on.
  double clock_s();
  /// When, on clock_s(), the robot last moved: the end of the last 1 ms of the base's motion above the rest
  /// speeds, or the moment a servo reached its goal (-infinity: never). Each device's own time, so a watcher
  /// that looks late (a loaded host) still learns when the robot came to rest, to the millisecond.
  double last_motion_s();

  void set_servo_error(std::uint8_t id, std::uint8_t bits);
  void unplug_arm();
  void reboot_base();

 private:
  void move_base(double dt_s);  // under the base's lock
  void move_arm(double dt_s);   // under the arm's lock
  RobotConfig config_;
  bool free_running_;
  SimArbotix arbotix_;
  SimBaseBoard board_;
  double x_ = 0, y_ = 0, psi_ = 0;
  double base_clock_s_ = 0, arm_clock_s_ = 0;  // each device's time on clock_s(), under its lock
  double base_moved_at_s_ = -std::numeric_limits<double>::infinity();  // the end of its last motion, on clock_s()
  double arm_moved_at_s_ = -std::numeric_limits<double>::infinity();
  std::unique_ptr<SimulatedSerialDevice> arm_device_, base_device_;
  std::vector<std::string> links_;
};

}  // namespace coop::drivers
