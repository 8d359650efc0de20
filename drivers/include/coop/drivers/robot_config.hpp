#pragma once
// The robot side's configuration files. A robot's (YAML; drivers/README.md has the format and an example): which agent it is,
// its arm's servos (IDs, models, directions, zeros, limits, the servos held still), its base board and wheel
// geometry, its motion-capture body, the actuator's rate and safety settings. Validated like a scenario:
// every problem named with its key, the file refused (config::FileError).
#include <cstdint>
#include <string>
#include <vector>

#include "coop/config/problem.hpp"
#include "coop/drivers/arm.hpp"
#include "coop/drivers/base.hpp"
#include "coop/drivers/qtm_client.hpp"
#include "coop/policy/actuator_safety.hpp"

namespace coop::drivers {

struct SerialSettings {
  std::string device;  ///< /dev/serial/by-id/... on a robot
  int baud = 0;
};

struct HeldServo {
  std::uint8_t id = 0;
  dynamixel::ServoModel model = dynamixel::mx_28();
};

struct RobotConfig {
  int agent_id = 0;
  double driver_period_s = 0.02;  ///< the drivers' loop on the real-time clock
  SerialSettings arm_serial, base_serial;
  ArmSettings arm;                ///< status_ids: the joints, then the held servos
  std::vector<HeldServo> held;    ///< torque on at their position, never commanded (the WidowX's unused motors)
  double fault_temperature_c = 60.0;  ///< a servo this hot stops the robot
  int failed_reads_for_fault = 3;     ///< consecutive periods without a joint's position
  BaseSettings base;
  std::string base_body;          ///< the motion-capture body of the base
  double mocap_timeout_s = 0.25;  ///< the own base pose older than this (or untracked) stops the robot: 2.5 periods of 0.1 s
  policy::ActuatorLimits limits;  ///< per joint of q = [x_B, y_B, psi_B, alpha_1..]
};

/// Parses and validates a robot configuration; `file` names it in the problems. Throws config::FileError.
RobotConfig parse_robot_config(const std::string& text, const std::string& file);
RobotConfig load_robot_config(const std::string& path);

/// The motion-capture participant's configuration: the QTM server and the bodies it publishes.
struct MocapConfig {
  QtmSettings qtm;
  std::vector<std::string> bodies;  ///< each must be a 6DOF body QTM knows
  /// How QTM's 9 rotation floats are ordered: column-major [R11 R21 R31 R12 ..] as the KTH-SML driver reads
  /// them (UNVERIFIED against a live QTM: commissioning checks it with a known yaw), or row-major.
  bool rotation_row_major = false;
};
MocapConfig parse_mocap_config(const std::string& text, const std::string& file);
MocapConfig load_mocap_config(const std::string& path);

}  // namespace coop::drivers
