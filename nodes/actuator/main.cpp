// coop-actuator: one robot's drivers as a DDS participant, on its Pi (docs/devices.md). Read -> step -> write:
// it reads its AgentCommand, the motion-capture frames and Stop / Rearm; the rules of what reaches the
// wheels and servos are policy::ActuatorSafety's (fresh commands only, clamps, expiry, watchdog, ramps, the
// e-stop latch) and which faults stop the robot policy::FaultMonitor's; it writes the measured AgentState
// (base pose from the motion capture, joints from the servos) once per motion-capture cycle, and an
// ActuatorStatus (what it applied, latencies, driver counters).
// Real-time clock: the drivers run every driver_period on the wall clock with the safety's output; a state
// is published at each frame with the newest joint reading. Lock-step clock (simulated devices that stand
// still between cycles): at frame k the joints are read and the state of k published; the command of k is
// put on the wire once, and the ActuatorStatus says so (the simulated world then advances one period).
// A fault latches the e-stop, stops the base board (its own latch) and holds the arm (torque on), and
// publishes a Stop naming the cause.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <thread>

#include "coop/core/names.hpp"
#include "coop/dds/node.hpp"
#include "coop/drivers/robot_config.hpp"
#include "coop/drivers/serial_port.hpp"
#include "coop/policy/actuator_safety.hpp"
#include "coop/policy/fault_monitor.hpp"

using namespace coop;
using namespace coop::dds;

namespace {

double wrap(double a) { return std::remainder(a, 2 * M_PI); }

// A robot that has had no command this many periods (after its first) stops the team: its controllers are
// alive (no peer was lost) but silent.
constexpr int kSilentForFaultPeriods = 5;

// Opens a serial device, trying again with the back-off until the start timeout passes.
void open_port(drivers::SerialPort& port, double deadline, const std::string& what) {
  drivers::ReopenBackoff backoff;
  std::string why;
  for (;;) {
    const double now = monotonic_s();
    if (backoff.due(now)) {
      if (port.open(&why)) return;
      backoff.failed(now);
      spdlog::warn("coop-actuator: {}: {}; trying again in {:.1f} s", what, why, backoff.next_attempt() - now);
    }
    if (stop_requested() || now > deadline) throw Error("coop-actuator: " + what + ": " + why);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

ExitCode run_actuator(NodeContext& ctx, const drivers::RobotConfig& rc, bool exit_on_stop) {
  const auto& sc = ctx.scenario;
  const std::string name = actuator_name(rc.agent_id);
  if (sc.model != scenario::Model::kinematic) {
    spdlog::error("{}: the scenario's model is dynamic: the robot's torque loop is not built (the actuator drives joint rates)", name);
    return ExitCode::bad_input;
  }
  int index = -1;
  for (std::size_t i = 0; i < sc.agents.size(); ++i)
    if (sc.agents[i].id == rc.agent_id) index = static_cast<int>(i);
  if (index < 0) {
    spdlog::error("{}: the robot configuration's robot {} is no agent of scenario {}", name, rc.agent_id, sc.name);
    return ExitCode::bad_input;
  }
  const auto& agent = sc.agents[static_cast<std::size_t>(index)];
  const int arm_joints = static_cast<int>(rc.arm.joints.size());
  if (agent.dof() != 3 + arm_joints) {
    spdlog::error("{}: the robot has {} arm joints, agent {} of the scenario {}", name, arm_joints, agent.id, agent.dof() - 3);
    return ExitCode::bad_input;
  }
  const bool lockstep = sc.simulation.clock == scenario::Clock::lockstep;
  const double h = sc.sampling_time_s;

  const double deadline = monotonic_s() + ctx.options.start_timeout_s;
  drivers::SerialPort arm_port(rc.arm_serial.device, rc.arm_serial.baud), base_port(rc.base_serial.device, rc.base_serial.baud);
  open_port(arm_port, deadline, "arm");
  open_port(base_port, deadline, "base");
  drivers::SerialLink arm_link(arm_port), base_link(base_port);
  drivers::ArmDriver arm(arm_link, rc.arm);
  drivers::BaseDriver base(base_link, rc.base);
  std::string why;
  if (!arm.enable(&why)) throw Error(name + ": " + why);
  auto attempts = [](const std::function<bool()>& f) {  // a board still booting, a busy host: a few tries
    for (int i = 0; i < 5; ++i)
      if (f()) return true;
    return false;
  };
  if (!attempts([&] { return base.hello(&why); })) throw Error(name + ": base board: " + why);
  if (!attempts([&] { return base.arm(&why); })) throw Error(name + ": base board: ARM: " + why);

  auto state_writer = make_writer(ctx.participant, ctx.topics.state(), qos::state);
  auto status_writer = make_writer(ctx.participant, ctx.topics.actuator_status(), qos::state);
  const Reader<coop_AgentCommand> command_reader(ctx.participant, ctx.topics.command(), qos::command_for(sc));
  auto mocap_reader = make_reader(ctx.participant, ctx.topics.mocap(), qos::state);
  auto rearm_reader = make_reader(ctx.participant, ctx.topics.rearm(), qos::rearm);
  WaitSet waitset(ctx.participant);
  waitset.attach(command_reader);
  waitset.attach(mocap_reader);
  waitset.attach(ctx.stop_reader);
  waitset.attach(rearm_reader);
  // every controller's command writer and state reader (a DNMPC agent each), not just one: a state of cycle 0
  // sent before its own controller matched would be lost to it (its topic is volatile)
  const int controllers = sc.scheme == scenario::Scheme::dnmpc ? static_cast<int>(sc.agents.size()) : 1;
  ctx.wait_until_matched(
      [&] {
        return matched_publications(command_reader.handle()) >= controllers && matched_publications(mocap_reader.handle()) >= 1 &&
               matched_subscriptions(state_writer.handle()) >= controllers;
      },
      "the controllers and the motion capture");
  spdlog::info("{}: armed ({} joints, base {} counts per wheel turn, {} clock)", name, arm_joints, base.counts_per_wheel_rev(),
               lockstep ? "lock-step" : "real-time");

  policy::ActuatorSafety safety(rc.limits);
  policy::FaultMonitor faults({rc.failed_reads_for_fault, rc.fault_temperature_c, rc.mocap_timeout_s});
  const auto my_id = static_cast<std::uint32_t>(rc.agent_id);
  Eigen::VectorXd q = agent.initial;  // the measured state: the pose from the capture, the joints from the servos
  Eigen::VectorXd qdot = Eigen::VectorXd::Zero(agent.dof());
  bool have_pose = false, joints_known = false;
  ActuatorStatusSample status;
  status.agent_id = my_id;
  std::uint32_t flags = 0;
  double command_arrival = -1.0;  // of a command not yet on the wire
  double virtual_t = 0.0;         // lock-step: the time of the simulated world (cycle x h)
  // real time: what went on the wire since the last frame (the integral of the rates, and over how long)
  Eigen::VectorXd wire_integral = Eigen::VectorXd::Zero(agent.dof());
  double wire_time = 0.0;
  double last_command_at = -1.0;  // real time: the newest valid command's arrival (none before the first)
  drivers::ReopenBackoff arm_backoff, base_backoff;

  auto stop_robot = [&](const std::string& reason) {
    std::string ignored;
    base.stop(1, &ignored);  // the board latches its own e-stop
    arm.hold();  // goal := present position, torque on (dropping torque would drop the object)
    status.detail = reason;
  };
  auto fault = [&](double t, const std::string& reason) {
    if (safety.latched()) return;
    spdlog::error("{}: {}: stopping the robot and the team", name, reason);
    safety.latch(t, reason);
    stop_robot(reason);
    write_stop(ctx.stop_writer, name, status.state_cycle, reason);
  };
  auto take_reading = [&](const drivers::JointReading& r, double t) {
    bool complete = true;
    for (int j = 0; j < arm_joints; ++j) {
      if (r.angle_rad[static_cast<std::size_t>(j)]) {
        q(3 + j) = *r.angle_rad[static_cast<std::size_t>(j)];
        qdot(3 + j) = r.rate_rad_s[static_cast<std::size_t>(j)].value_or(0.0);
      } else {
        complete = false;
      }
    }
    joints_known = joints_known || complete;
    std::optional<policy::ServoStatusReport> report;
    if (r.status) report = policy::ServoStatusReport{r.status->id, drivers::dynamixel::describe_errors(r.status->error), r.status->temperature_c};
    if (const auto f = faults.arm(complete, report, arm.link_lost())) fault(t, *f);
    if (r.status && r.status->error) flags |= kFlagServoError;
  };
  // the world-frame rates turned into the body frame at the yaw the base will have halfway through the period
  // (the thesis' inputs are world rates held over a period; a body-frame command at the start yaw would drift
  // off them as the base turns: second order this way)
  auto drive_base = [&](double t, const Eigen::VectorXd& out, double period) {
    const auto b = base.cycle(q(2) + 0.5 * out(2) * period, out(0), out(1), out(2));
    if (b.valid) {
      const double c = std::cos(q(2)), s = std::sin(q(2));
      qdot(0) = c * b.twist.vx_m_s - s * b.twist.vy_m_s;
      qdot(1) = s * b.twist.vx_m_s + c * b.twist.vy_m_s;
      qdot(2) = b.twist.wz_rad_s;
    }
    if (const auto f = faults.base(b.valid, base.link_fault(), b.rebooted, base.link_lost())) {
      flags |= kFlagLinkFault;
      fault(t, *f);
    }
  };
  auto arm_rates = [&](const Eigen::VectorXd& out) { return std::vector<double>(out.data() + 3, out.data() + out.size()); };
  auto publish_status = [&] {
    const auto& a = arm.counters();
    status.stamp_s = monotonic_s();
    status.safety = policy::to_string(safety.state());
    status.arm_transactions = a.tx;
    status.arm_timeouts = a.rx_timeout;
    status.arm_failed_reads = a.failed_reads;
    status.arm_bad_checksums = arm.parser_counters().bad_checksum;
    status.arm_resync_bytes = arm.parser_counters().resync_bytes;
    status.base_transactions = base.counters().transactions;
    status.base_missed_replies = base.counters().missed_replies;
    status.commands_taken = safety.counters().taken;
    status.commands_rejected = safety.counters().rejected;
    write_actuator_status(status_writer, status);
  };

  // a lost serial link is reopened with the back-off (the robot stays latched until an operator re-arms)
  auto reopen = [&](double now, drivers::SerialPort& port, drivers::ReopenBackoff& backoff, const char* what,
                  const std::function<bool(std::string*)>& greet) {
    if (port.is_open() || !backoff.due(now)) return;
    std::string w;
    if (port.open(&w) && greet(&w)) {
      backoff.succeeded();
      spdlog::warn("{}: {} link back on {}{}", name, what, port.path(), safety.latched() ? " (latched until a Rearm)" : "");
    } else {
      port.close();
      backoff.failed(now);
    }
  };
  ctx.report(coop_LIFECYCLE_RUNNING, 0);
  double next_tick = monotonic_s();
  for (;;) {
    const double now = monotonic_s();
    const double t = lockstep ? virtual_t : now;
    // read: Stops and re-arms
    std::string reason;
    if (ctx.stop_received(&reason)) {
      if (!safety.latched()) {
        safety.latch(t, reason);
        stop_robot(reason);
      }
      publish_status();
      if (reason == "finished" || exit_on_stop) {
        dds_wait_for_acks(status_writer.handle(), ctx.ack_timeout());
        return reason == "finished" ? ExitCode::ok : ExitCode::participant_failed;
      }
      spdlog::warn("{}: e-stop latched ({}); waiting for an operator's Rearm", name, reason);
    }
    if (stop_requested()) {
      stop_robot("interrupted");
      return ExitCode::participant_failed;
    }
    rearm_reader.take_each([&](const coop_Rearm& r) {
      if (!ctx.checker.rearm(r) || (r.agent_id != my_id && r.agent_id != kEveryRobot) || !safety.latched()) return;
      std::string w;
      if (!base.arm(&w)) {
        spdlog::error("{}: re-arm by {}: the base board did not arm: {}", name, text(r.operator_name), w);
        return;
      }
      spdlog::warn("{}: re-armed by {}", name, text(r.operator_name));
      safety.rearm(t);
      last_command_at = -1.0;  // the silence that counts is the one after the next fresh command, not the latched time
      status.detail.clear();
      flags = 0;
    });
    // read: the motion capture's frames; each new cycle's state goes out
    mocap_reader.take_each_with_info([&](const coop_MocapFrame& raw, const dds_sample_info_t& info) {
      const auto m = ctx.checker.mocap(raw, info.publication_handle);
      if (!m) return;
      if (lockstep) virtual_t = m->cycle * h;
      const double tf = lockstep ? virtual_t : now;
      if (!lockstep && m->cycle > status.state_cycle) {  // the mean of the rates on the wire over the cycle that ended
        if (wire_time > 0) {
          status.rates_cycle = m->cycle - 1;
          status.applied_rates = wire_integral / wire_time;
        }
        wire_integral.setZero();
        wire_time = 0.0;
      }
      const BodySample* body = m->body(rc.base_body);
      if (!body) {
        fault(tf, "mocap: the frames carry no body " + rc.base_body);
        return;
      }
      if (const auto f = faults.pose(tf, rc.base_body, body->tracked)) {
        flags |= kFlagUntracked;
        fault(tf, *f);
        if (!lockstep) publish_status();  // the last cycle's rates still reach the record
        return;
      }
      q(0) = body->position_m(0);
      q(1) = body->position_m(1);
      q(2) = have_pose ? q(2) + wrap(body->yaw_rad() - q(2)) : agent.initial(2) + wrap(body->yaw_rad() - agent.initial(2));
      have_pose = true;
      if (m->cycle > 0) safety.end_of_period(m->cycle - 1);
      if (lockstep) {  // the world stands still: a read that timed out (a loaded host) is tried again
        drivers::JointReading r = arm.read();
        for (int attempt = 1; attempt < 3 && std::any_of(r.angle_rad.begin(), r.angle_rad.end(), [](const auto& a) { return !a; }); ++attempt)
          r = arm.read();
        take_reading(r, tf);
      }
      if (!joints_known) return;  // nothing to publish yet (faults counts the unread periods)
      if (safety.state() == policy::ActuatorSafety::State::stale) flags |= kFlagStaleCommand;
      if (safety.latched()) flags |= kFlagEstop;
      write_state(state_writer, my_id, m->cycle, q, qdot, flags);
      flags &= ~(kFlagStaleCommand | kFlagUntracked);
      status.frame_to_state_ms = (monotonic_s() - m->stamp_s) * 1e3;
      status.state_cycle = m->cycle;
      ctx.last_cycle = m->cycle;
      if (!lockstep) publish_status();
    });
    // read: this robot's commands
    command_reader.take_each_with_info([&](const coop_AgentCommand& raw, const dds_sample_info_t& info) {
      if (raw.agent_id != my_id) return;
      const auto c = ctx.checker.command(raw, info.publication_handle);
      if (!c) return;
      last_command_at = now;
      const double tc = lockstep ? c->cycle * h : now;
      if (c->mode == coop_COMMAND_STOP) {  // the controller stops this robot: taken whatever its cycle
        safety.controller_stop(tc, c->cycle);
      } else if (const std::string rejected = safety.command(tc, c->cycle, c->values, c->expiry_s); !rejected.empty()) {
        if (safety.counters().rejected == 1 || safety.counters().rejected % 100 == 0)
          spdlog::warn("{}: command of cycle {} rejected: {} ({} so far)", name, c->cycle, rejected, safety.counters().rejected);
        return;
      }
      status.command_cycle = std::max(status.command_cycle, c->cycle);
      command_arrival = now;
      if (!lockstep) {
        next_tick = now;  // a fresh command goes on the wire at once, the drivers' period re-phased to it
        return;
      }
      // lock-step: this command is the period's one driver cycle
      virtual_t = tc;
      const Eigen::VectorXd out = safety.output(tc, q);
      arm.command(drivers::JointReading{std::vector<std::optional<double>>(q.data() + 3, q.data() + q.size()), {}, {}},
                  arm_rates(out), h);
      drive_base(tc, out, h);
      arm.ping_board();  // the board has taken the sync write before the world is told to move on
      status.applied = true;
      status.command_to_wire_ms = (monotonic_s() - command_arrival) * 1e3;
      status.rates_cycle = status.command_cycle;
      status.applied_rates = out;  // held over the whole period
      command_arrival = -1.0;
      publish_status();
    });
    if (!lockstep) {  // a lost serial link is reopened with the back-off (the robot stays latched until a re-arm)
      reopen(now, arm_port, arm_backoff, "arm", [&](std::string* w) { return arm.enable(w); });
      reopen(now, base_port, base_backoff, "base", [&](std::string* w) { return base.hello(w); });
    }
    // step: the real-time drivers' period
    if (!lockstep && now >= next_tick) {
      const drivers::JointReading r = arm.read();
      take_reading(r, now);
      const Eigen::VectorXd out = safety.output(now, q);
      arm.command(r, arm_rates(out), rc.driver_period_s);
      drive_base(now, out, rc.driver_period_s);
      wire_integral += out * rc.driver_period_s;
      wire_time += rc.driver_period_s;
      if (have_pose)
        if (const auto f = faults.pose_age(now, rc.base_body)) fault(now, *f);
      // no command at all for a while (the controllers alive but silent; a controller's STOP is a command): the
      // robot is at rest by now, and the team is told
      if (last_command_at >= 0 && now - last_command_at > kSilentForFaultPeriods * h && !safety.latched())
        fault(now, "commands: none for " + std::to_string(kSilentForFaultPeriods) + " periods (" + safety.reason() + ")");
      if (command_arrival >= 0) {
        status.applied = true;
        status.command_to_wire_ms = (monotonic_s() - command_arrival) * 1e3;
        command_arrival = -1.0;
      }
      next_tick = std::max(next_tick + rc.driver_period_s, now);
    }
    const double wait = lockstep ? 0.05 : std::max(0.0, std::min(0.005, next_tick - monotonic_s()));
    waitset.wait(wait);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coop-actuator: one robot's arm and base drivers as a DDS participant, with the Pi-side safety"};
  NodeOptions options;
  add_common_options(app, options);
  std::string robot_path;
  bool exit_on_stop = false;
  app.add_option("--robot", robot_path, "the robot's configuration file")->required();
  app.add_flag("--exit-on-stop", exit_on_stop,
               "end once a Stop has stopped the robot (a simulated run); on a robot it stays up, latched, until a Rearm");
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  const auto config = load_configuration("coop-actuator", robot_path, [](const std::string& f) { return drivers::load_robot_config(f); });
  if (!config) return code(ExitCode::bad_input);
  return run_node(actuator_name(config->agent_id), options, [&](NodeContext& ctx) { return run_actuator(ctx, *config, exit_on_stop); });
}
