// coop-cnmpc: the centralized NMPC as a DDS participant. Each cycle: wait for every agent's state of cycle
// k (bounded), solve, publish every agent's command and one ObjectPlan (agent_id 4294967295).
#include <map>

#include "coop/control/team_controller.hpp"
#include "coop/dds/node.hpp"
#include "coop/service/cpu_variant.hpp"

using namespace coop;
using namespace coop::dds;

namespace {

ExitCode run_cnmpc(NodeContext& ctx) {
  const auto& sc = ctx.scenario;
  if (sc.scheme != scenario::Scheme::cnmpc) throw Error("coop-cnmpc: the scenario's scheme is not cnmpc");
  control::CnmpcTeam team(sc);
  ControllerEndpoints io(ctx);
  auto& [state_reader, command_writer, plan_writer, stop_writer, waitset] = io;
  ctx.wait_until_matched(
      [&] { return matched_publications(state_reader.handle()) >= 1 && matched_subscriptions(command_writer.handle()) >= 1; },
      "the sim");
  std::map<std::uint32_t, std::size_t> index;
  for (std::size_t i = 0; i < sc.agents.size(); ++i) index[static_cast<std::uint32_t>(sc.agents[i].id)] = i;
  const bool dynamic = sc.model == scenario::Model::dynamic;
  std::map<std::uint32_t, std::map<std::uint32_t, dds::StateSample>> by_cycle;  // cycle -> agent -> state
  std::map<std::uint32_t, double> first_arrival;                                // cycle -> its first state's arrival
  const bool compensates = control::compensates_latency(sc);
  policy::CommandLatency latency = control::command_latency(sc);
  long last_done = -1;
  for (;;) {
    std::string reason;
    if (ctx.stop_received(&reason)) {
      for (const auto& a : sc.agents)
        write_command(command_writer, static_cast<std::uint32_t>(a.id), static_cast<std::uint32_t>(std::max(last_done, 0L)),
                      dynamic ? Eigen::VectorXd() : Eigen::VectorXd::Zero(a.dof()), kCnmpcName, 0.0,
                      coop_COMMAND_STOP);  // the newest cycle's: not a stream going back; the dynamic plant brakes
      dds_wait_for_acks(command_writer.handle(), ctx.ack_timeout());
      return reason == "finished" ? ExitCode::ok : ExitCode::participant_failed;
    }
    if (stop_requested()) return ExitCode::participant_failed;
    state_reader.take_each_with_info([&](const coop_AgentState& raw, const dds_sample_info_t& info) {
      const auto s = ctx.checker.state(raw, info.publication_handle);
      if (s && static_cast<long>(s->cycle) > last_done) {
        by_cycle[s->cycle][s->agent_id] = *s;
        first_arrival.emplace(s->cycle, monotonic_s());
      }
    });
    bool solved = false;
    for (auto it = by_cycle.begin(); it != by_cycle.end() && !solved;) {
      if (it->second.size() < sc.agents.size()) break;
      const std::uint32_t k = it->first;
      std::vector<Eigen::VectorXd> q(sc.agents.size()), qd(dynamic ? sc.agents.size() : 0);
      for (const auto& [id, state] : it->second) {
        q[index.at(id)] = state.q;
        if (dynamic) qd[index.at(id)] = state.qdot;
      }
      // on the real-time clock the commands act the latency after the states' instant: plan from there (cycle
      // 0's commands start the sim's clock: none then)
      if (compensates && k > 0) {
        const double start = monotonic_s();
        latency.step_started(start);
        team.plan_latency(latency.after(first_arrival.at(k), start));
      }
      const auto inputs = team.step(q, qd);
      const control::Plan& plan = team.plan();
      for (std::size_t i = 0; i < sc.agents.size() && ctx.options.sends_command(k); ++i)
        write_command(command_writer, static_cast<std::uint32_t>(sc.agents[i].id), k, inputs[i], kCnmpcName,
                      kCommandHoldPeriods * sc.sampling_time_s, command_mode(sc, plan.source == policy::PlanSource::stopped));
      if (compensates && k > 0) latency.command_sent(monotonic_s());
      const policy::ObjectPlan object_plan = team.object_plan();
      write_plan(plan_writer, kCnmpcPlanId, k, 0, sc.sampling_time_s, object_plan,
                 {kCnmpcName, plan.result, plan.source, object_plan.object_poses}, plan.shifts);
      ctx.report(coop_LIFECYCLE_RUNNING, k, "", plan.result.solve_time_s * 1e3);
      team.prepare();  // the next cycle's preparation while its states are on their way
      last_done = k;
      by_cycle.erase(by_cycle.begin(), std::next(it));
      first_arrival.erase(first_arrival.begin(), first_arrival.upper_bound(k));
      solved = true;
    }
    if (!solved) waitset.wait(0.05);
  }
}

}  // namespace

int main(int argc, char** argv) {
  coop::service::exec_cpu_variant(argv);
  CLI::App app{"coop-cnmpc: the centralized NMPC of the team as a DDS participant"};
  NodeOptions options;
  add_common_options(app, options);
  add_controller_options(app, options);
  if (const int code = parse_command_line(app, argc, argv); code >= 0) return code;
  return run_node(kCnmpcName, options, run_cnmpc);
}
