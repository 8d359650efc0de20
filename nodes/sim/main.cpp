// coop-sim: the plant as a DDS participant, kinematic or dynamic (the closed chain with every robot's inner
// loop, which turns the NMPC's accelerations into torques). Lock-step clock: publishes every agent's state of cycle k,
// waits until every agent's command of cycle k has arrived (or the lock-step timeout passed: a missing
// command is the stop input, zero rates or the dynamic model's braking, counted as a deadline miss; cycle 0 waits the start-up timeout), advances
// the plant one sampling period, repeats. Real-time clock: cycle 0 as in lock-step, then one period per
// sampling time of wall clock, each command applied from its arrival (zero-order hold on the latest), a
// cycle whose commands do not all arrive within its period a deadline miss, a command held no longer than
// its expiry, a robot that held one command for 3 periods stopped (the watchdog). At the end it publishes the
// final states and Stop("finished").
#include <unistd.h>

#include <map>
#include <set>
#include <memory>
#include <optional>

#include "coop/core/names.hpp"
#include "coop/dds/node.hpp"
#include "coop/policy/command_hold.hpp"
#include "coop/sim/delay_line.hpp"
#include "coop/sim/dynamic_team.hpp"
#include "coop/sim/kinematic_plant.hpp"
#include "coop/service/cpu_variant.hpp"
#include "devices.hpp"

using namespace coop;
using namespace coop::dds;

namespace {

// The commands of one cycle k, each agent's first (an older cycle's are stale: ignored).
class CycleCommands {
 public:
  CycleCommands(NodeContext& ctx, const Reader<coop_AgentCommand>& reader, const std::map<std::uint32_t, std::size_t>& index, int k)
      : ctx_(ctx), reader_(reader), index_(index), k_(static_cast<std::uint32_t>(k)), have_(index.size(), false) {}
  /// Takes what has arrived; on_command(i, sample) for each agent's first of cycle k.
  template <class F>
  void take(F&& on_command) {
    reader_.take_each_with_info([&](const coop_AgentCommand& raw, const dds_sample_info_t& info) {
      const auto c = ctx_.checker.command(raw, info.publication_handle);
      if (!c || c->cycle != k_) return;
      const std::size_t i = index_.at(c->agent_id);
      if (have_[i]) return;
      have_[i] = true;
      ++received_;
      on_command(i, *c);
    });
  }
  bool have(std::size_t i) const { return have_[i]; }
  std::size_t received() const { return received_; }
  bool all() const { return received_ == have_.size(); }

 private:
  NodeContext& ctx_;
  const Reader<coop_AgentCommand>& reader_;
  const std::map<std::uint32_t, std::size_t>& index_;
  std::uint32_t k_;
  std::vector<bool> have_;
  std::size_t received_ = 0;
};

// A Stop came (logged) or the process was asked to end.
bool stopped(NodeContext& ctx, int k) {
  std::string reason;
  if (ctx.stop_received(&reason)) {
    spdlog::warn("coop-sim: stop at cycle {}: {}", k, reason);
    return true;
  }
  return stop_requested();
}

// Lock-step: waits for every command of cycle k, at most `wait_s` (a miss is counted and logged). False: stopped.
template <class F>
bool wait_for_commands(NodeContext& ctx, WaitSet& waitset, CycleCommands& commands, int k, double wait_s, F&& on_command) {
  const double deadline = monotonic_s() + wait_s;
  while (!commands.all()) {
    if (stopped(ctx, k)) return false;
    commands.take(on_command);
    if (commands.all()) break;
    if (monotonic_s() > deadline) {
      ++ctx.deadline_misses;
      spdlog::warn("coop-sim: cycle {}: {} of {} commands within {} s; the rest {}", k, commands.received(), ctx.scenario.agents.size(),
                   wait_s, ctx.scenario.model == scenario::Model::dynamic ? "brake" : "hold still");
      break;
    }
    waitset.wait(0.05);
  }
  return true;
}

double cycle_wait_s(const NodeContext& ctx, int k) {
  // the controllers' first solve is cold (solver set-up, no warm start): the deadline applies from their first
  // commands on, and cycle 0 gets the start-up timeout (a robot does not move before then anyway)
  return k == 0 ? std::max(ctx.options.start_timeout_s, ctx.options.lockstep_timeout_s) : ctx.options.lockstep_timeout_s;
}

// What the cycle loop drives and publishes: the kinematic plant, or the dynamic team (the closed chain with
// every robot's inner loop, sim::DynamicTeam). The controllers see the past measurement (the delay line).
class SimulatedTeam {
 public:
  virtual ~SimulatedTeam() = default;
  /// Publishes cycle k's true and measured states (the dynamic model: with q', and the plant's own sample);
  /// `applied`: the inputs over cycle k - 1 (real time: those in effect at its end).
  virtual void publish(std::uint32_t k, const std::vector<Eigen::VectorXd>& applied) = 0;
  virtual void advance(const std::vector<Eigen::VectorXd>& inputs, double dt_s) = 0;
  /// The input of a robot without a command (missing, expired, stopped; a STOP that carries none): zero rates,
  /// or the dynamic model's braking from the present state.
  virtual Eigen::VectorXd stop_input(std::size_t robot) const = 0;
  /// Whether the hold must re-evaluate stop_input over time (it is not a constant zero).
  virtual bool braking() const = 0;
  Eigen::VectorXd input_of(std::size_t robot, const CommandSample& c) const { return c.carries_values ? c.values : stop_input(robot); }
};

class KinematicTeam final : public SimulatedTeam {
 public:
  KinematicTeam(const NodeContext& ctx, const Writer<coop_AgentState>& state, const Writer<coop_AgentState>& truth)
      : sc_(ctx.scenario), plant_(sc_), delay_(sc_.simulation.delay_s, sc_.sampling_time_s), state_(state), truth_(truth) {}
  void publish(std::uint32_t k, const std::vector<Eigen::VectorXd>& applied) override {
    const auto& measured = delay_.push(plant_.measure());
    for (std::size_t i = 0; i < sc_.agents.size(); ++i) {
      const auto id = static_cast<std::uint32_t>(sc_.agents[i].id);
      write_state(truth_, id, k, plant_.states()[i], applied.empty() ? Eigen::VectorXd::Zero(sc_.agents[i].dof()) : applied[i]);
      write_state(state_, id, k, measured[i]);
    }
  }
  void advance(const std::vector<Eigen::VectorXd>& inputs, double dt_s) override { plant_.advance(inputs, dt_s); }
  Eigen::VectorXd stop_input(std::size_t robot) const override { return Eigen::VectorXd::Zero(sc_.agents.at(robot).dof()); }
  bool braking() const override { return false; }

 private:
  const scenario::Scenario& sc_;
  sim::KinematicPlant plant_;
  sim::DelayLine delay_;
  const Writer<coop_AgentState>& state_;
  const Writer<coop_AgentState>& truth_;
};

class DynamicTeam final : public SimulatedTeam {
 public:
  DynamicTeam(const NodeContext& ctx, const Writer<coop_AgentState>& state, const Writer<coop_AgentState>& truth,
              const Writer<coop_PlantSample>& plant)
      : sc_(ctx.scenario), team_(sc_), delay_(sc_.simulation.delay_s, sc_.sampling_time_s), state_(state), truth_(truth), plant_(plant) {}
  void publish(std::uint32_t k, const std::vector<Eigen::VectorXd>& applied) override {
    auto [q, qd] = team_.measure();
    std::vector<Eigen::VectorXd> stacked;
    for (std::size_t i = 0; i < q.size(); ++i) stacked.push_back((Eigen::VectorXd(2 * q[i].size()) << q[i], qd[i]).finished());
    const auto& seen = delay_.push(stacked);
    const auto& truth = team_.state();
    for (std::size_t i = 0; i < sc_.agents.size(); ++i) {
      const auto id = static_cast<std::uint32_t>(sc_.agents[i].id);
      const auto n = seen[i].size() / 2;
      write_state(truth_, id, k, truth.q[i], truth.qd[i]);
      write_state(state_, id, k, seen[i].head(n), seen[i].tail(n));
    }
    const sim::PlantSample& p = team_.sample();
    PlantSampleView v;
    v.cycle = k;
    v.object_pose = truth.object_pose;
    v.object_velocity = truth.object_velocity;
    v.joint_velocities = truth.qd;
    if (k > 0) v.applied = applied;
    v.torques = p.torque;
    v.saturated_agents = static_cast<std::uint32_t>(p.saturated_agents);
    v.max_internal_force = p.max_internal_force;
    v.energy_j = p.energy_j;
    v.work_j = p.work_j;
    v.position_residual = p.position_residual;
    v.velocity_residual = p.velocity_residual;
    write_plant_sample(plant_, v);
  }
  void advance(const std::vector<Eigen::VectorXd>& inputs, double dt_s) override { team_.advance(inputs, dt_s); }
  Eigen::VectorXd stop_input(std::size_t robot) const override { return team_.braking_input(robot); }
  bool braking() const override { return true; }

 private:
  const scenario::Scenario& sc_;
  sim::DynamicTeam team_;
  sim::DelayLine delay_;
  const Writer<coop_AgentState>& state_;
  const Writer<coop_AgentState>& truth_;
  const Writer<coop_PlantSample>& plant_;
};

ExitCode run_sim(NodeContext& ctx, bool without_recorder) {
  const auto& sc = ctx.scenario;
  const bool realtime = sc.simulation.clock == scenario::Clock::realtime;
  const bool dynamic = sc.model == scenario::Model::dynamic;
  auto state_writer = make_writer(ctx.participant, ctx.topics.state(), qos::state);
  auto true_writer = make_writer(ctx.participant, ctx.topics.true_state(), qos::state);
  std::optional<Writer<coop_PlantSample>> plant_writer;  // the dynamic model's record
  if (dynamic) plant_writer.emplace(make_writer(ctx.participant, ctx.topics.plant(), qos::state));
  auto& stop_writer = ctx.stop_writer;
  const auto mission_writer = ctx.publish_mission();
  const Reader<coop_AgentCommand> command_reader(ctx.participant, ctx.topics.command(), qos::command_for(sc));
  WaitSet waitset(ctx.participant);
  waitset.attach(command_reader);
  waitset.attach(ctx.stop_reader);


  // start: every controller reports READY (it sees everything it needs), and the sim sees them and the recorder
  const auto controllers = sim_devices::controller_names(sc);
  auto status_reader = make_reader(ctx.participant, ctx.topics.status(), qos::status);
  sim_devices::StartStatuses starting;
  auto& lifecycle = starting.lifecycle;
  try {
    ctx.wait_until_matched(
        [&] {
          starting.take(ctx, status_reader);
          for (const auto& c : controllers) {
            if (!lifecycle.count(c) || lifecycle[c] != coop_LIFECYCLE_READY) return starting.waiting(c + " READY");
            if (!without_recorder && !starting.recorded.count(c)) return starting.waiting(c + "'s writers matched by the recorder");
          }
          starting.waiting_for = "the controllers' and the recorder's endpoints";
          return matched_publications(command_reader.handle()) >= static_cast<int>(controllers.size()) &&
                 matched_subscriptions(state_writer.handle()) >= static_cast<int>(controllers.size()) &&
                 (without_recorder || (matched_subscriptions(true_writer.handle()) >= 1 &&
                                       (!plant_writer || matched_subscriptions(plant_writer->handle()) >= 1) &&
                                       lifecycle[kRecorderName] == coop_LIFECYCLE_READY));  // its readers matched every stream
        },
        without_recorder ? "every controller" : "every controller and the recorder");
  } catch (const Error& e) {  // say which part of the start is missing
    throw Error(std::string(e.what()) + " (still waiting for " + starting.waiting_for + ")");
  }
  ctx.report(coop_LIFECYCLE_RUNNING, 0);
  spdlog::info("coop-sim: running {} ({} agents, {} steps, {} clock)", sc.name, sc.agents.size(), sc.steps(),
               realtime ? "real-time" : "lock-step");

  std::map<std::uint32_t, std::size_t> index;
  for (std::size_t i = 0; i < sc.agents.size(); ++i) index[static_cast<std::uint32_t>(sc.agents[i].id)] = i;
  std::unique_ptr<SimulatedTeam> team;
  if (dynamic)
    team = std::make_unique<DynamicTeam>(ctx, state_writer, true_writer, *plant_writer);
  else
    team = std::make_unique<KinematicTeam>(ctx, state_writer, true_writer);
  const int steps = sc.steps();
  std::vector<Eigen::VectorXd> applied;  // the inputs applied over the previous period (real time: those in effect
                                         // at its end); none before cycle 1
  std::vector<int> sizes;                // each robot's input: its joints, or the dynamic CNMPC's 5
  for (std::size_t i = 0; i < sc.agents.size(); ++i) sizes.push_back(static_cast<int>(team->stop_input(i).size()));
  // real time: the zero-order hold of each robot's latest command, with its expiry and the watchdog; a robot
  // without a command brakes (the dynamic model) or holds still
  policy::CommandHold hold(sizes, qos::kCommandDeadlinePeriods);
  hold.on_expired = [&](std::size_t i, double) {
    if (hold.expired_commands() == 1 || hold.expired_commands() % 100 == 0)
      spdlog::warn("coop-sim: agent {}: its command expired before the next one came ({} so far): stopped",
                   sc.agents[i].id, hold.expired_commands());
  };
  if (team->braking()) hold.stop_input = [&](std::size_t i) { return team->stop_input(i); };
  const policy::CommandHold::Advance drive = [&](const std::vector<Eigen::VectorXd>& inputs, double dt) { team->advance(inputs, dt); };
  double period_start = 0.0;
  for (int k = 0; k <= steps; ++k) {
    team->publish(static_cast<std::uint32_t>(k), applied);  // this cycle's states
    ctx.last_cycle = static_cast<std::uint32_t>(k);
    if (k == steps) break;
    CycleCommands commands(ctx, command_reader, index, k);
    if (!realtime || k == 0) {
      // lock-step (and the real-time clock's cycle 0): wait for every command of cycle k, bounded; a missing
      // command is the stop input
      std::vector<Eigen::VectorXd> inputs(sc.agents.size());
      std::vector<double> expiry_s(sc.agents.size(), 0.0);
      if (!wait_for_commands(ctx, waitset, commands, k, cycle_wait_s(ctx, k), [&](std::size_t i, const CommandSample& c) {
            inputs[i] = team->input_of(i, c);
            expiry_s[i] = c.expiry_s;
          }))
        return ExitCode::participant_failed;
      for (std::size_t i = 0; i < inputs.size(); ++i)
        if (!commands.have(i)) inputs[i] = team->stop_input(i);
      // the record is whole from cycle 0: cycle 1 comes once the recorder has every stream's cycle 0
      // (dds::kRecorderHeardFirstCycle), bounded by the lock-step timeout (then the record may miss cycles)
      if (k == 0 && !without_recorder) {
        const double deadline = monotonic_s() + ctx.options.lockstep_timeout_s;
        while (!starting.recorder_heard_first_cycle && monotonic_s() < deadline) {
          if (stopped(ctx, k)) return ExitCode::participant_failed;
          starting.take(ctx, status_reader);
          if (!starting.recorder_heard_first_cycle) usleep(1000);
        }
        if (!starting.recorder_heard_first_cycle)
          spdlog::warn("coop-sim: the recorder did not confirm cycle 0 within {} s: its record may miss the first cycles",
                       ctx.options.lockstep_timeout_s);
      }
      if (!realtime) {
        team->advance(inputs, sc.sampling_time_s);
        applied = inputs;
        continue;
      }
      // the real-time clock starts now, with every first command in
      period_start = monotonic_s();
      hold.start(period_start);
      for (std::size_t i = 0; i < inputs.size(); ++i)
        if (commands.have(i)) hold.accept(i, inputs[i], 0, period_start, expiry_s[i], drive);
    }
    // real time: the period runs over [period_start, period_start + h) on the wall clock; each command of
    // cycle k takes effect when it arrives, the plant driven piecewise between arrivals and expiries
    const double period_end = period_start + sc.sampling_time_s;
    for (;;) {
      if (stopped(ctx, k)) return ExitCode::participant_failed;
      commands.take([&](std::size_t i, const CommandSample& c) {
        hold.accept(i, team->input_of(i, c), static_cast<std::uint32_t>(k), std::min(monotonic_s(), period_end), c.expiry_s, drive);
      });
      const double now = monotonic_s();
      if (now >= period_end) break;
      waitset.wait(std::min(0.05, period_end - now));
    }
    hold.advance_to(period_end, drive);
    if (!commands.all() && k > 0) ++ctx.deadline_misses;
    // the watchdog, behind the commands' expiry (a controller may send long ones). Its trigger is the commands'
    // DDS deadline QoS (3 periods, offered by the controllers, requested here); the notification names only the
    // last instance that missed, and robots miss together when a host stalls: the hold checks every robot by
    // its cycles too
    dds_requested_deadline_missed_status_t missed{};
    check(dds_get_requested_deadline_missed_status(command_reader.handle(), &missed), "deadline missed status");
    std::optional<std::size_t> named;  // the robot the notification names
    if (missed.total_count_change > 0) {
      coop_AgentCommand key{};
      if (dds_instance_get_key(command_reader.handle(), missed.last_instance_handle, &key) == DDS_RETCODE_OK &&
          index.count(key.agent_id))
        named = index.at(key.agent_id);
      coop_AgentCommand_free(&key, DDS_FREE_CONTENTS);
    }
    for (std::size_t i : hold.watchdog(static_cast<std::uint32_t>(k), named))
      spdlog::warn("coop-sim: agent {}: the same command for {} periods{}: stopped", sc.agents[i].id,
                   k - static_cast<int>(hold.last_answered_cycle(i)) + 1, named && *named == i ? " (its DDS deadline missed)" : "");
    applied = hold.rates();
    // the next period starts on the grid, or now if this one overran by a whole period
    period_start = monotonic_s() > period_end + sc.sampling_time_s ? monotonic_s() : period_end;
  }
  if (hold.expired_commands() > 0)
    spdlog::warn("coop-sim: {} commands expired before their successors came", hold.expired_commands());
  write_stop(stop_writer, kSimName, static_cast<std::uint32_t>(steps), "finished");
  dds_wait_for_acks(stop_writer.handle(), DDS_SECS(2));
  dds_wait_for_acks(true_writer.handle(), DDS_SECS(2));
  if (plant_writer) dds_wait_for_acks(plant_writer->handle(), DDS_SECS(2));
  return ExitCode::ok;
}

}  // namespace

int main(int argc, char** argv) {
  coop::service::exec_cpu_variant(argv);
  CLI::App app{"coop-sim: the simulated team plant as a DDS participant (lock-step or real-time clock)"};
  NodeOptions options;
  add_common_options(app, options);
  bool without_recorder = false;
  app.add_flag("--without-recorder", without_recorder,
               "start without waiting for a reader of the true states (no `coop run` or `coop record` records the run)");
  sim_devices::Options devices;
  app.add_option("--devices-dir", devices.dir,
                 "run the world through simulated devices: the robots' configuration files (robot-<id>.yaml) are here, "
                 "and the QTM server's port and the device report go here");
  app.add_option("--qtm-port", devices.qtm_port,
                 "with --devices-dir: the QTM server on this port on every interface (default: an ephemeral port on "
                 "127.0.0.1, written to DIR/qtm-port)")
      ->check(CLI::Range(1, 65535));
  app.add_option("--inject-device-fault", devices.inject, "fault injection (tests): KIND@SECONDS on the first robot");
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  devices.without_recorder = without_recorder;
  return run_node(kSimName, options, [&](NodeContext& ctx) {
    return devices.dir.empty() ? run_sim(ctx, without_recorder) : sim_devices::run(ctx, devices);
  });
}
