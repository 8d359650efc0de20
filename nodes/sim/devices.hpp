#pragma once
// coop-sim --devices-dir DIR: the world of a run through the devices. Only the physics is simulated: each
// robot's ArbotiX + servos and base board on ptys or TCP ports (drivers::SimulatedRobot, from
// DIR/robot-<id>.yaml), and a QTM server streaming the bases and the object from the true world (with the
// scenario's motion-capture noise): on 127.0.0.1, its port written to DIR/qtm-port, or on --qtm-port on every
// interface (the deployment across containers). The cycle clock is coop-mocap's: the true state of
// cycle k is the world at the frame of cycle k. Lock-step: the QTM stream is gated, one frame per cycle, and
// the world moves one period once every actuator has put its command of the cycle on the wire. Real time:
// the devices move on the wall clock. After a Stop the world runs on until every robot is at rest (at most
// 1 s) and DIR/devices.json records when each came to rest, with the injected fault.
#include <map>
#include <set>
#include <string>
#include <vector>

#include "coop/dds/node.hpp"

namespace coop::sim_devices {

struct Options {
  std::string dir;
  int qtm_port = 0;  ///< 0: an ephemeral port on 127.0.0.1
  bool without_recorder = false;
  /// Fault injection: "KIND@SECONDS" with KIND servo-overload, arm-unplug, base-reboot, mocap-stall,
  /// untracked (each on the first robot); empty: none.
  std::string inject;
};

ExitCode run(dds::NodeContext& ctx, const Options& options);

/// The run's controllers' participant names: an agent per robot (DNMPC), or the CNMPC.
std::vector<std::string> controller_names(const scenario::Scenario& scenario);

/// The team's statuses while the sim waits to start (either world): each participant's newest lifecycle
/// state, the controllers whose writers the recorder's readers matched (their statuses say
/// dds::kRecorderMatched), and what the start still waits for (said when it times out).
struct StartStatuses {
  std::map<std::string, coop_Lifecycle> lifecycle;
  std::set<std::string> recorded;
  bool recorder_heard_first_cycle = false;  ///< the recorder's dds::kRecorderHeardFirstCycle came
  std::string waiting_for;
  void take(dds::NodeContext& ctx, const dds::Reader<coop_ParticipantStatus>& reader);
  /// Notes what is missing; false (the start is not ready).
  bool waiting(const std::string& what) {
    waiting_for = what;
    return false;
  }
};

}  // namespace coop::sim_devices
