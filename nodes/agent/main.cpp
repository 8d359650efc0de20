// coop-agent: one robot's DNMPC as a DDS participant (docs/architecture.md: the DNMPC cycle). Read -> step -> write,
// the handoff's rules in policy::PlanHandoff.
// Each cycle: take this agent's state of cycle k; a follower waits for the plans of cycle k of the leader
// and of the higher-ranked agents it couples to (every one) or avoids; solves; publishes its command and its ObjectPlan of cycle k.
// A plan that is late past the wait bound is replaced by the newest one, shifted to cycle k, and flagged;
// one older than the horizon stops the robot (zero command, Stop with the reason). Before the first plan of the
// agents it follows has arrived it holds still (zero command), for less than the horizon. Never waits unboundedly.
#include <algorithm>
#include <chrono>
#include <map>
#include <thread>

#include "coop/core/names.hpp"
#include "coop/control/team_controller.hpp"
#include "coop/dds/node.hpp"
#include "coop/policy/plan_handoff.hpp"
#include "coop/service/cpu_variant.hpp"

using namespace coop;
using namespace coop::dds;

namespace {

ExitCode run_agent(NodeContext& ctx, int agent_id) {
  const auto& sc = ctx.scenario;
  int index = -1;
  for (std::size_t i = 0; i < sc.agents.size(); ++i)
    if (sc.agents[i].id == agent_id) index = static_cast<int>(i);
  if (index < 0) throw Error("coop-agent: the scenario has no agent " + std::to_string(agent_id));
  if (sc.scheme != scenario::Scheme::dnmpc) throw Error("coop-agent: the scenario's scheme is not dnmpc");
  control::DnmpcAgent agent(sc, index);
  int leader_id = -1;
  for (const auto& a : sc.agents)
    if (a.priority == 1) leader_id = a.id;
  std::vector<int> awaited;  // plans this agent needs each cycle: the leader's, the coupled and the avoided agents'
  if (!agent.is_leader()) awaited.push_back(leader_id);
  for (const auto* list : {&agent.coupled_agents(), &agent.avoided_agents()})
    for (int j : *list)
      if (sc.agents[j].id != leader_id && std::find(awaited.begin(), awaited.end(), sc.agents[j].id) == awaited.end())
        awaited.push_back(sc.agents[j].id);
  // the plan wait applies once there is a plan to fall back to; the first plans come from a cold solve and get
  // the start-up timeout, as the sim's cycle 0 does
  const bool realtime = sc.simulation.clock == scenario::Clock::realtime;
  policy::PlanHandoff::Settings wait;
  wait.horizon = sc.horizon;
  wait.startup_wait_s = std::max(ctx.options.start_timeout_s, ctx.options.lockstep_timeout_s);
  wait.plan_wait_s = ctx.options.plan_wait_s >= 0 ? ctx.options.plan_wait_s
                     : realtime                    ? 0.5 * sc.sampling_time_s  // the period's first half
                                                   : ctx.options.lockstep_timeout_s;
  policy::PlanHandoff handoff(awaited, wait);

  ControllerEndpoints io(ctx);
  auto& [state_reader, command_writer, plan_writer, stop_writer, waitset] = io;
  auto plan_reader = make_reader(ctx.participant, ctx.topics.plan(), qos::plan);
  waitset.attach(plan_reader);

  ctx.wait_until_matched(
      [&] {
        // every other agent writes plans: a count of the awaited ones alone could be met by the wrong writers
        return matched_publications(plan_reader.handle()) >= static_cast<int>(sc.agents.size()) - 1 &&
               matched_publications(state_reader.handle()) >= 1 && matched_subscriptions(command_writer.handle()) >= 1;
      },
      "the sim and the higher-ranked agents");
  const std::string name = participant_name(agent_id);
  const auto my_id = static_cast<std::uint32_t>(agent_id);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(sc.agents[index].dof());
  const bool dynamic = sc.model == scenario::Model::dynamic;
  // this agent's newest state not yet answered (handoff.pending() its cycle): q, or [q; q'] for the dynamic model
  Eigen::VectorXd pending_state;
  std::uint32_t last_cycle = 0;
  // the real-time clock's command latency: the pending state's arrival, the steps' durations
  const bool compensates = control::compensates_latency(sc);
  policy::CommandLatency latency = control::command_latency(sc);
  double state_arrival = 0.0;
  // this robot stopped, and a Stop for the team saying why (every participant ends)
  const auto stop_team = [&](std::uint32_t k, const std::string& why) {
    spdlog::error("{}", why);
    write_command(command_writer, my_id, k, agent.stop_input(pending_state), name, 0.0, coop_COMMAND_STOP);
    write_stop(stop_writer, name, k, why);
    dds_wait_for_acks(stop_writer.handle(), DDS_SECS(1));
    return ExitCode::participant_failed;
  };
  for (;;) {
    // read
    std::string reason;
    if (ctx.stop_received(&reason)) {
      // the stop belongs to the newest cycle (an older one would read as a stream going backwards)
      // (no values: the dynamic plant brakes a STOP without any by its own rule)
      write_command(command_writer, my_id, handoff.pending().value_or(last_cycle), dynamic ? Eigen::VectorXd() : zero, name, 0.0,
                    coop_COMMAND_STOP);
      dds_wait_for_acks(command_writer.handle(), ctx.ack_timeout());
      return reason == "finished" ? ExitCode::ok : ExitCode::participant_failed;
    }
    if (stop_requested()) return ExitCode::participant_failed;
    state_reader.take_each_with_info([&](const coop_AgentState& raw, const dds_sample_info_t& info) {
      if (raw.agent_id != my_id) return;
      const auto s = ctx.checker.state(raw, info.publication_handle);
      const double now = monotonic_s();
      if (s && handoff.state_arrived(s->cycle, now)) {
        pending_state = dynamic ? Eigen::VectorXd((Eigen::VectorXd(2 * s->q.size()) << s->q, s->qdot).finished()) : s->q;
        state_arrival = now;
      }
    });
    plan_reader.take_each_with_info([&](const coop_ObjectPlan& raw, const dds_sample_info_t& info) {
      const auto& from = handoff.awaited();
      if (std::find(from.begin(), from.end(), static_cast<int>(raw.agent_id)) == from.end()) return;  // not checked
      if (const auto p = ctx.checker.plan(raw, info.publication_handle)) handoff.plan_arrived(p->cycle, p->object_plan());
    });
    // step
    const auto d = handoff.decide(monotonic_s());
    const std::uint32_t k = d.cycle;
    const auto late = static_cast<std::uint32_t>(handoff.late_handoffs());
    switch (d.verdict) {
      case policy::PlanHandoff::Verdict::wait:
        waitset.wait(0.05);
        continue;
      case policy::PlanHandoff::Verdict::hold_still:
        spdlog::warn("{}: {}: holding still", name, d.why);
        write_command(command_writer, my_id, k, agent.stop_input(pending_state), name, 0.0, command_mode(sc, false));
        ctx.report(coop_LIFECYCLE_RUNNING, k, "", 0.0, late);
        break;
      case policy::PlanHandoff::Verdict::stop:
        return stop_team(k, name + ": " + d.why);
      case policy::PlanHandoff::Verdict::solve:
      case policy::PlanHandoff::Verdict::solve_late: {
        const policy::ObjectPlan* leader = agent.is_leader() ? nullptr : &d.plans.at(leader_id);
        std::vector<const policy::ObjectPlan*> higher, coupled;
        for (int j : agent.avoided_agents()) higher.push_back(&d.plans.at(sc.agents[j].id));
        for (int j : agent.coupled_agents()) coupled.push_back(&d.plans.at(sc.agents[j].id));
        // on the real-time clock the command acts the latency after the state's instant: plan from there (cycle
        // 0's commands start the sim's clock: none then)
        if (compensates && k > 0) {
          const double start = monotonic_s();
          latency.step_started(start);
          agent.plan_latency(latency.after(state_arrival, start));
        }
        const control::Plan& plan = agent.step(pending_state, leader, higher, coupled);
        if (!agent.is_leader() && plan.source == policy::PlanSource::stopped) {
          // a follower with no plan left stands, and the leader would drag the object through the grasp: the
          // team stops (in one process the team holds still instead, control::TeamController)
          return stop_team(k, name + ": no plan left: it cannot follow the leader's plan (" + ocp::to_string(plan.result.status) + ")");
        }
        const policy::ObjectPlan object_plan = agent.object_plan();
        policy::SolveReport report{name, plan.result, plan.source, object_plan.object_poses};
        if (d.verdict == policy::PlanHandoff::Verdict::solve_late) report.source = policy::PlanSource::fallback;  // flagged
        // write
        if (ctx.options.sends_command(k))
          write_command(command_writer, my_id, k, agent.command(plan, agent.planned_from()), name, kCommandHoldPeriods * sc.sampling_time_s,
                        command_mode(sc, plan.source == policy::PlanSource::stopped));
        if (compensates && k > 0) latency.command_sent(monotonic_s());
        if (ctx.options.inject_plan_delay_s > 0 && k % 10 == 5)
          std::this_thread::sleep_for(std::chrono::duration<double>(ctx.options.inject_plan_delay_s));
        write_plan(plan_writer, my_id, k, static_cast<std::uint32_t>(agent.rank()), sc.sampling_time_s, object_plan, report,
                   plan.shifts);
        ctx.report(coop_LIFECYCLE_RUNNING, k, "", plan.result.solve_time_s * 1e3, late);
        // the next cycle's preparation (RTI: shift and linearize), while the state and the plans are on their way:
        // when they come, only the feedback step is left on the chain
        agent.prepare();
        break;
      }
    }
    last_cycle = k;
  }
}

}  // namespace

int main(int argc, char** argv) {
  coop::service::exec_cpu_variant(argv);
  CLI::App app{"coop-agent: one robot's decentralized NMPC as a DDS participant"};
  NodeOptions options;
  add_common_options(app, options);
  add_agent_options(app, options);
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  return run_node(participant_name(options.agent_id), options,
                  [&](NodeContext& ctx) { return run_agent(ctx, options.agent_id); });
}
