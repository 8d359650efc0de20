#pragma once
// `coop run --transport dds`: every participant its own process on a private DDS domain, pinned to the
// loopback interface; this process records the run from the samples it hears.
#include <functional>
#include <optional>
#include <string>

#include "coop/run/recorder.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/sim/inproc_run.hpp"

namespace coop::dds_run {

struct Options {
  std::string scenario_path;
  std::string out_dir;
  std::string bin_dir;         ///< where coop-sim, coop-agent, coop-cnmpc are
  std::uint32_t domain = 0;
  double lockstep_timeout_s = 10.0;
  double plan_wait_s = -1.0;           ///< < 0: the agents' default (the lock-step timeout)
  double inject_leader_plan_delay_s = 0.0;  ///< fault injection: the leader's plan late every 10th cycle
  double inject_recorder_stall_s = 0.0;     ///< fault injection: the recorder stops taking samples this long at cycle 10
  /// Through simulated devices: coop-sim hosts the robots' hardware and a QTM server, each robot has its
  /// coop-actuator and the capture its coop-mocap (OUT/devices holds their configuration files).
  bool devices = false;
  std::string inject_device_fault;          ///< fault injection: KIND@SECONDS (coop-sim --inject-device-fault)
  int inject_controller_silence = -1;       ///< fault injection: the controllers send no command from this cycle on
  /// DDS Security for every participant (their identities by name, this process's "coop"); empty: off
  std::string security_dir;
};

struct Result {
  run::Summary summary;
  int exit_code = 0;            ///< 0 or 3 (a participant or the middleware failed)
  std::string failure;          ///< which participant, and why
  std::string failure_log_tail; ///< the last lines of the failed participant's log, indented (or empty)
};

Result run(const scenario::Scenario& scenario, const Options& options, run::Recorder& recorder,
           const std::function<void(const sim::Progress&)>& progress);

/// The Cyclone DDS profile that keeps a run on the loopback interface (deploy/cyclonedds/loopback.xml).
std::string loopback_profile();

}  // namespace coop::dds_run
