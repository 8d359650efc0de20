#pragma once
// The configuration files of a run through simulated devices (coop-sim --devices-dir hosts the hardware):
// each robot's (robot-<id>.yaml, for its coop-actuator and for the sim, which models the devices it names)
// and the motion capture's (mocap.yaml, for coop-mocap). `coop run --devices simulated` writes them with the
// devices on ptys under the run's folder; `coop simulated-devices --host H` with the devices behind TCP ports
// of host H (the deployment across containers, docs/deploy.md).
#include <optional>
#include <string>

#include "coop/scenario/scenario.hpp"

namespace coop::device_files {

/// The TCP ports of robot `id`'s simulated arm and base board (4000 + 10 id + 1, + 2), and the QTM server's.
int arm_port(int id);
int base_port(int id);
constexpr int kQtmPort = 22223;

/// The configuration file of a simulated robot for `agent` (its servos 2, 3, ... for the joints, servo 1
/// held, the lab's base; its pose stale after 1.5 sampling periods) with its devices at `arm_device` and
/// `base_device` (paths, or tcp://HOST:PORT). `reply_timeout_s`: the arm's and the base's (the lab's 0.015 s
/// and 0.02 s on the real-time clock; in lock-step the world waits, and a simulated device descheduled on a
/// loaded host is late, not lost).
std::string robot_config(const scenario::AgentSpec& agent, double sampling_time_s, const std::string& arm_device,
                         const std::string& base_device, std::optional<double> reply_timeout_s = std::nullopt);

/// The motion capture's file: the QTM server at host:port; lock-step one frame per cycle, real time 100 Hz
/// when that is a whole multiple of the sampling rate.
std::string mocap_config(const scenario::Scenario& scenario, const std::string& host, int port);

/// Writes DIR/robot-<id>.yaml for every agent: the devices on ptys linked at DIR/robot-<id>-arm and -base
/// when `tcp_host` is empty, else behind tcp://TCP_HOST:arm_port(id) and base_port(id).
void write_robot_configs(const scenario::Scenario& scenario, const std::string& dir, const std::string& tcp_host);

}  // namespace coop::device_files
