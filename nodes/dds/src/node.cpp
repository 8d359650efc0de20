#include "coop/dds/node.hpp"

#include "coop/service/journal_log.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <thread>

namespace coop::dds {

void add_common_options(CLI::App& app, NodeOptions& o) {
  app.add_option("--scenario", o.scenario_path, "scenario file (YAML)")->required();
  app.add_option("--domain", o.domain, "DDS domain id of the run")->required()->check(CLI::Range(0, 232));
  app.add_option("--start-timeout", o.start_timeout_s, "s to wait for the other participants at start")->check(CLI::PositiveNumber);
  app.add_option("--lockstep-timeout", o.lockstep_timeout_s, "s to wait for one cycle's inputs in lock-step");
  app.add_option("--security-dir", o.security_dir,
                 "DDS Security: the PKI deploy/security/make-pki.sh made (this participant's identity is its name); "
                 "default $COOP_SECURITY_DIR, empty: off")
      ->envname("COOP_SECURITY_DIR");
}

void add_controller_options(CLI::App& app, NodeOptions& o) {
  app.add_option("--inject-silence-from", o.inject_silence_from,
                 "fault injection: send no command from this cycle on (and stay alive)");
}

void add_agent_options(CLI::App& app, NodeOptions& o) {
  add_controller_options(app, o);
  app.add_option("--agent", o.agent_id, "this robot's agent id in the scenario")->required();
  app.add_option("--plan-wait", o.plan_wait_s, "s to wait for the higher ranks' plans of a cycle (default: the lock-step timeout)");
  app.add_option("--inject-plan-delay", o.inject_plan_delay_s, "fault injection: delay this agent's plan by this many s every 10th cycle");
}

NodeContext::NodeContext(const std::string& n, const NodeOptions& o)
    : name(n),
      options(o),
      scenario(scenario::load_scenario(o.scenario_path)),
      scenario_hash(dds::scenario_hash(o.scenario_path)),
      participant(o.domain, Security::in(o.security_dir, n)),
      topics(participant),
      status(make_writer(participant, topics.status(), qos::status)),
      stop_reader(make_reader(participant, topics.stop(), qos::stop)),
      stop_writer(make_writer(participant, topics.stop(), qos::stop)),
      peer_status(make_reader(participant, topics.status(), qos::status)),
      checker(scenario) {}

void NodeContext::report(coop_Lifecycle state, std::uint32_t cycle, const std::string& detail, double solve_ms,
                         std::uint32_t fallback_count) {
  fallbacks = std::max(fallbacks, fallback_count);
  last_cycle = std::max(last_cycle, cycle);
  progress();
  // once the recorder matched this participant's writers, every status says so (a status keeps only its newest
  // sample: a RUNNING right after would hide a one-off)
  write_status(status, name, state, cycle, solve_ms, fallbacks, static_cast<std::uint32_t>(checker.dropped()),
               detail.empty() && recorder_matched_ ? kRecorderMatched : detail, deadline_misses);
}

void NodeContext::progress() {
  const double now = monotonic_s();
  service_watchdog.progress(now);
  if (service_watchdog.ping_due(now) && !notifier.watchdog()) spdlog::warn("{}: service watchdog: {}", name, notifier.last_error());
}

ControllerEndpoints::ControllerEndpoints(NodeContext& ctx)
    : state_reader(make_reader(ctx.participant, ctx.topics.state(), qos::state)),
      command_writer(ctx.participant, ctx.topics.command(), qos::command_for(ctx.scenario)),
      plan_writer(make_writer(ctx.participant, ctx.topics.plan(), qos::plan)),
      stop_writer(ctx.stop_writer),
      waitset(ctx.participant) {
  waitset.attach(state_reader);
  waitset.attach(ctx.stop_reader);
  ctx.await_recorder({command_writer.handle(), plan_writer.handle()});
}

int matched_subscriptions(dds_entity_t writer) {
  dds_publication_matched_status_t st{};
  check(dds_get_publication_matched_status(writer, &st), "publication matched status");
  return static_cast<int>(st.current_count);
}

int matched_publications(dds_entity_t reader) {
  dds_subscription_matched_status_t st{};
  check(dds_get_subscription_matched_status(reader, &st), "subscription matched status");
  return static_cast<int>(st.current_count);
}

Writer<coop_Mission> NodeContext::publish_mission() const {
  auto writer = make_writer(participant, topics.mission(), qos::latched);
  coop_Mission mission{};
  copy_string(mission.scenario_name, scenario.name);
  mission.scenario_hash = scenario_hash;
  mission.agents = static_cast<std::uint32_t>(scenario.agents.size());
  mission.steps = static_cast<std::uint32_t>(scenario.steps());
  writer.write(mission);
  return writer;
}

void NodeContext::wait_until_matched(const std::function<bool()>& ready, const std::string& what) {
  const double deadline = monotonic_s() + options.start_timeout_s;
  double next_extension = 0.0;
  while (!ready()) {
    // a frozen start is the start timeout's to catch (systemd arms the watchdog at READY): extend it each second
    if (notifier.enabled() && monotonic_s() >= next_extension) {
      next_extension = monotonic_s() + 1.0;
      if (!notifier.extend_start_timeout(3.0)) spdlog::warn("{}: service manager: {}", name, notifier.last_error());
    }
    if (stop_requested()) throw Error(name + ": interrupted while waiting for " + what);
    if (monotonic_s() > deadline)
      throw Error(name + ": " + what + " did not appear within " + std::to_string(options.start_timeout_s) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  report(coop_LIFECYCLE_READY, 0);
  if (!notifier.ready(name + ": " + what + " matched")) spdlog::warn("{}: service manager: {}", name, notifier.last_error());
}

bool NodeContext::stop_received(std::string* reason) {
  progress();  // every participant's loop turns through here
  take_peer_statuses();  // first: who is whom, for the Stops' sources
  bool got = false;
  stop_reader.take_each_with_info([&](const coop_Stop& s, const dds_sample_info_t& info) {
    const auto valid = checker.stop(s, participant_of(stop_reader.handle(), info.publication_handle));
    if (!valid) return;
    got = true;
    if (*valid == "finished") finished_ = true;
    else spdlog::warn("{}: Stop from {}: {}: stopping", name, text(s.source), *valid);
    stop_reason = *valid == "finished" ? *valid : "Stop from " + text(s.source) + ": " + *valid;
    if (reason) *reason = *valid;
  });
  if (got || finished_) return got;
  if (const auto lost = lost_peer()) {
    const std::string why = "lost participant " + *lost;
    spdlog::error("{}: {}: stopping the team", name, why);
    peer_lost_ = true;
    stop_reason = why;
    write_stop(stop_writer, name, 0, why);
    dds_wait_for_acks(stop_writer.handle(), ack_timeout());
    if (reason) *reason = why;
    return true;
  }
  return false;
}

void NodeContext::take_peer_statuses() {
  // which writer is whose: the publication handle of each participant's status samples
  peer_status.take_each_with_info([&](const coop_ParticipantStatus& s, const dds_sample_info_t& info) {
    if (!checker.status(s, participant_of(peer_status.handle(), info.publication_handle))) return;
    const std::string peer = text(s.name);
    // the recorder is no peer of the control loop: the team runs on without it (its record then ends)
    if (peer != name && peer != kRecorderName) peer_writers_[info.publication_handle] = {peer, s.state};
    if (peer == kRecorderName) recorder_status_writer_ = info.publication_handle;
  });
  report_recorder_match();
}

std::optional<std::string> NodeContext::lost_peer() {
  // the liveliness first, then the samples: a peer's last status reaches this reader before its writer's end
  // (same writer, in order), so a peer that ended after reporting FINISHED is seen as finished, not lost
  dds_liveliness_changed_status_t st{};
  check(dds_get_liveliness_changed_status(peer_status.handle(), &st), "liveliness changed status");
  take_peer_statuses();
  if (st.not_alive_count_change <= 0 && st.alive_count_change >= 0) return std::nullopt;
  const auto it = peer_writers_.find(st.last_publication_handle);
  if (it == peer_writers_.end()) {
    // the status names only the last writer to lapse, and reading it clears the count: when that one is no
    // peer (the recorder's, cut off with the rest) the others that lapsed with it are peers all the same
    if (st.not_alive_count_change > 1)
      return "(not named: " + std::to_string(st.not_alive_count_change) +
             " status writers' liveliness lapsed at once, the last no peer's)";
    return std::nullopt;  // not a participant of this run (or not yet seen)
  }
  const auto& [peer, last_state] = it->second;
  // a lapsed lease (killed, hung, cut off), or a writer that went away before its participant finished
  if (st.not_alive_count_change > 0) return peer + " (its liveliness lapsed)";
  // (a peer that ended STOPPED ended because the team was stopped: the Stop that says why is out already)
  if (st.alive_count_change < 0 && last_state != coop_LIFECYCLE_FINISHED && last_state != coop_LIFECYCLE_STOPPED)
    return peer + " (it ended before the run finished)";
  return std::nullopt;
}

void NodeContext::report_recorder_match() {
  if (recorder_matched_ || recorded_writers_.empty() || recorder_status_writer_ == 0) return;
  if (!recorder_) {  // the recorder's participant, from its status writer (asked again until the answer comes)
    dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(peer_status.handle(), recorder_status_writer_);
    if (!e) return;
    recorder_ = e->participant_key;
    dds_builtintopic_free_endpoint(e);
  }
  for (const dds_entity_t w : recorded_writers_) {
    dds_instance_handle_t readers[64];
    const dds_return_t n = dds_get_matched_subscriptions(w, readers, 64);
    bool matched = false;
    for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 64) && !matched; ++i)
      if (dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(w, readers[i])) {
        matched = std::memcmp(e->participant_key.v, recorder_->v, sizeof recorder_->v) == 0;
        dds_builtintopic_free_endpoint(e);
      }
    if (!matched) return;
  }
  recorder_matched_ = true;
  spdlog::info("{}: the recorder's readers matched its writers", name);
  report(coop_LIFECYCLE_READY, 0, kRecorderMatched);
}

int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? code(ExitCode::ok) : code(ExitCode::bad_input);
  }
  return -1;
}

int run_node(const std::string& name, const NodeOptions& options, const std::function<ExitCode(NodeContext&)>& body) {
  install_stop_signals();
  service::use_journal_format_when_on_journal();
  spdlog::flush_on(spdlog::level::info);  // a log to a file is not lost when the process is killed
  std::unique_ptr<NodeContext> ctx;
  try {
    ctx = std::make_unique<NodeContext>(name, options);
  } catch (const config::FileError& e) {
    for (const auto& p : e.problems()) spdlog::error("{}: {}", name, p.to_string());
    return code(ExitCode::bad_input);
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", name, e.what());
    return code(ExitCode::participant_failed);
  }
  // the journal's account of the run: its start, and its end with the reason and a one-line summary
  spdlog::info("{}: started: scenario {} ({}), domain {}{}", name, ctx->scenario.name, options.scenario_path, options.domain,
               ctx->notifier.enabled() ? ", under the service manager" : "");
  auto log_end = [&](ExitCode exit, const std::string& why) {
    const std::string summary = fmt::format("last cycle {}, {} fallbacks, {} invalid samples dropped, {} deadline misses", ctx->last_cycle,
                                            ctx->fallbacks, ctx->checker.dropped(), ctx->deadline_misses);
    if (exit == ExitCode::ok) spdlog::info("{}: ended: {}: {}", name, why, summary);
    else spdlog::error("{}: ended (exit {}): {}: {}", name, code(exit), why, summary);
    ctx->notifier.stopping(why);
  };
  try {
    ctx->report(coop_LIFECYCLE_STARTING, 0);
    const ExitCode exit = body(*ctx);
    // STOPPED: it ended because the team was stopped (a Stop came, or it lost a peer and said so): its peers do
    // not count it as lost (a Stop is out already); FAILED: for a reason of its own
    ctx->report(exit == ExitCode::ok                                 ? coop_LIFECYCLE_FINISHED
                : !ctx->stop_reason.empty() && !stop_requested() ? coop_LIFECYCLE_STOPPED
                                                                   : coop_LIFECYCLE_FAILED,
                ctx->last_cycle);
    log_end(exit, exit == ExitCode::ok ? "finished" : stop_requested()           ? "interrupted by a signal"
                       : !ctx->stop_reason.empty() ? ctx->stop_reason
                                                   : "failed (see above)");
    dds_wait_for_acks(ctx->status.handle(), ctx->ack_timeout());  // the final counts reach the recorder
    if (ctx->checker.dropped() > 0)
      spdlog::warn("{}: dropped {} invalid samples (last: {})", name, ctx->checker.dropped(), ctx->checker.last_reason());
    return code(exit);
  } catch (const std::exception& e) {
    log_end(ExitCode::participant_failed, e.what());
    return code(ExitCode::participant_failed);
  }
}

}  // namespace coop::dds
