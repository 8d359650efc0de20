// coop-agent: one robot's DNMPC as a DDS participant (agent.md: architecture.md's DNMPC cycle).
// Each cycle: take this agent's state of cycle k; a follower waits for the plans of cycle k of the leader
// and of the higher-ranked agents it avoids; solves; publishes its command and its ObjectPlan of cycle k.
// A plan that is late past the wait bound is replaced by the newest one, shifted to cycle k, and flagged;
// one older than the horizon stops the robot (zero command, Stop with the reason). Before the first plan of the
// agents it follows has arrived it holds still (zero command), for less than the horizon. Never waits unboundedly.
#include <chrono>
#include <map>
#include <thread>

#include "coop/dds/node.hpp"

using namespace coop;
using namespace coop::dds;

namespace {

int run_agent(NodeContext& ctx, int agent_id) {
  const auto& sc = ctx.scenario;
  int index = -1;
  for (std::size_t i = 0; i < sc.agents.size(); ++i)
    if (sc.agents[i].id == agent_id) index = static_cast<int>(i);
  if (index < 0) throw Error("coop-agent: the scenario has no agent " + std::to_string(agent_id));
  if (sc.scheme != scenario::Scheme::dnmpc) throw Error("coop-agent: the scenario's scheme is not dnmpc");
  control::DnmpcAgent agent(sc, index);
  int leader_index = -1;
  for (std::size_t i = 0; i < sc.agents.size(); ++i)
    if (sc.agents[i].priority == 1) leader_index = static_cast<int>(i);
  const auto leader_id = static_cast<std::uint32_t>(sc.agents[leader_index].id);
  std::vector<std::uint32_t> awaited;  // plans this agent needs each cycle: the leader's and the avoided agents'
  if (!agent.is_leader()) awaited.push_back(leader_id);
  for (int j : agent.avoided_agents())
    if (static_cast<std::uint32_t>(sc.agents[j].id) != leader_id) awaited.push_back(static_cast<std::uint32_t>(sc.agents[j].id));

  ControllerEndpoints io(ctx);
  auto& [state_reader, command_writer, plan_writer, stop_writer, waitset] = io;
  auto plan_reader = make_reader(ctx.participant, ctx.topics.plan, qos::plan);
  waitset.attach(plan_reader);

  ctx.wait_until_matched(
      [&] {
        // every other agent writes plans: a count of the awaited ones alone could be met by the wrong writers
        return matched_publications(plan_reader.handle()) >= static_cast<int>(sc.agents.size()) - 1 &&
               matched_publications(state_reader.handle()) >= 1 && matched_subscriptions(command_writer.handle()) >= 1;
      },
      "the sim and the higher-ranked agents");
  const std::string name = "agent-" + std::to_string(agent_id);
  const bool realtime = sc.simulation.clock == scenario::Clock::realtime;
  const auto my_id = static_cast<std::uint32_t>(agent_id);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(sc.agents[index].dof());
  std::optional<StateSample> pending;      // this agent's newest state not yet answered
  std::map<std::uint32_t, PlanSample> newest;  // newest plan per awaited agent
  long last_done = -1;
  std::uint32_t fallbacks = 0;
  double waiting_since = 0.0;
  for (;;) {
    std::string reason;
    if (ctx.stop_received(&reason)) {
      // the stop belongs to the newest cycle (an older one would read as a stream going backwards)
      const auto cycle = pending ? pending->cycle : static_cast<std::uint32_t>(std::max(last_done, 0L));
      write_command(command_writer, my_id, cycle, zero, name, 0.0, true);
      dds_wait_for_acks(command_writer.handle(), ctx.ack_timeout());
      return reason == "finished" ? kExitOk : kExitFailure;
    }
    if (stop_requested()) return kExitFailure;
    state_reader.take_each([&](const coop_AgentState& raw) {
      if (raw.agent_id != my_id) return;
      const auto s = ctx.checker.state(raw);
      if (s && static_cast<long>(s->cycle) > last_done) {
        pending = *s;
        waiting_since = monotonic_s();
      }
    });
    plan_reader.take_each([&](const coop_ObjectPlan& raw) {
      if (std::find(awaited.begin(), awaited.end(), raw.agent_id) == awaited.end()) return;
      const auto p = ctx.checker.plan(raw);
      if (p) newest[p->agent_id] = *p;
    });
    if (pending) {
      const std::uint32_t k = pending->cycle;
      bool all_current = true;
      for (std::uint32_t id : awaited)
        if (!newest.count(id) || newest[id].cycle != k) all_current = false;
      // the plan wait applies once there is a plan to fall back to; the first plans come from a cold solve and get
      // the start-up timeout, as the sim's cycle 0 does
      bool have_all = true;
      for (std::uint32_t id : awaited) have_all = have_all && newest.count(id);
      const double wait_s = !have_all ? std::max(ctx.options.start_timeout_s, ctx.options.lockstep_timeout_s)
                            : ctx.options.plan_wait_s >= 0 ? ctx.options.plan_wait_s
                            : realtime                     ? 0.5 * sc.sampling_time_s  // the period's first half
                                                           : ctx.options.lockstep_timeout_s;
      const bool late = monotonic_s() - waiting_since > wait_s;
      if (all_current || late) {
        std::map<std::uint32_t, control::ObjectPlan> used;
        bool too_old = false;
        for (std::uint32_t id : awaited) {
          // a plan never received counts as one of cycle -1: the first handoff may be late by less than the horizon
          const long age = static_cast<long>(k) - (newest.count(id) ? static_cast<long>(newest[id].cycle) : -1L);
          if (age >= sc.horizon) too_old = true;
          else if (newest.count(id)) used[id] = newest[id].shifted(static_cast<int>(age));
        }
        if (!all_current) ++fallbacks;
        if (!too_old && used.size() < awaited.size()) {
          // no plan yet to shift (the first handoff is late, e.g. a cold first solve on a loaded host): hold still
          spdlog::warn("{}: no plan yet from the agents it follows at cycle {}: holding still", name, k);
          write_command(command_writer, my_id, k, zero, name, 0.0, false);
          ctx.report(coop_LIFECYCLE_RUNNING, k, "", 0.0, fallbacks);
          last_done = k;
          pending.reset();
          continue;
        }
        if (too_old) {
          const std::string why = name + ": the plans it needs are older than the horizon at cycle " + std::to_string(k);
          spdlog::error("{}", why);
          write_command(command_writer, my_id, k, zero, name, 0.0, true);
          write_stop(stop_writer, name, k, why);
          dds_wait_for_acks(stop_writer.handle(), DDS_SECS(1));
          return kExitFailure;
        }
        const control::ObjectPlan* leader = agent.is_leader() ? nullptr : &used.at(leader_id);
        std::vector<const control::ObjectPlan*> higher;
        for (int j : agent.avoided_agents()) higher.push_back(&used.at(static_cast<std::uint32_t>(sc.agents[j].id)));
        const control::Plan& plan = agent.step(pending->q, leader, higher);
        const control::ObjectPlan object_plan = agent.object_plan();
        control::SolveReport report{name, plan.result, plan.source, object_plan.object_poses};
        if (!all_current) report.source = control::PlanSource::fallback;  // the handoff was late: flagged
        write_command(command_writer, my_id, k, plan.inputs[0], name, kCommandHoldPeriods * sc.sampling_time_s,
                      plan.source == control::PlanSource::stopped);
        if (ctx.options.inject_plan_delay_s > 0 && k % 10 == 5)
          std::this_thread::sleep_for(std::chrono::duration<double>(ctx.options.inject_plan_delay_s));
        write_plan(plan_writer, my_id, k, static_cast<std::uint32_t>(agent.rank()), sc.sampling_time_s, object_plan, report,
                   plan.shifts);
        ctx.report(coop_LIFECYCLE_RUNNING, k, "", plan.result.solve_time_s * 1e3, fallbacks);
        last_done = k;
        pending.reset();
        continue;
      }
    }
    waitset.wait(0.05);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coop-agent: one robot's decentralized NMPC as a DDS participant"};
  NodeOptions options;
  add_common_options(app, options);
  app.add_option("--agent", options.agent_id, "this robot's agent id in the scenario")->required();
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  return run_node("agent-" + std::to_string(options.agent_id), options,
                  [&](NodeContext& ctx) { return run_agent(ctx, options.agent_id); });
}
