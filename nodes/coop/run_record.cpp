#include "run_record.hpp"

#include <fstream>

#include <nlohmann/json.hpp>

#include "coop/core/names.hpp"
#include "coop/dds/node.hpp"

namespace coop::dds_run {

RunRecord::RunRecord(const scenario::Scenario& sc, std::uint64_t scenario_file_hash, dds::Participant& participant,
                     const dds::Topics& topics, run::Recorder& recorder, std::function<void(const sim::Progress&)> progress,
                     double start_s)
    : sc_(sc),
      recorder_(recorder),
      progress_(std::move(progress)),
      start_s_(start_s),
      dynamic_(sc.model == scenario::Model::dynamic),
      steps_(sc.steps()),
      // keep-all until taken: `coop` is not in the lock-step loop, and a keep-last 32 reader lost true states
      // when coop was descheduled for 32 cycles on a loaded host
      true_reader_(participant, topics.true_state(), dds::qos::record(dds::qos::state)),
      command_reader_(participant, topics.command(), dds::qos::record(dds::qos::command)),
      plan_reader_(participant, topics.plan(), dds::qos::record(dds::qos::plan)),
      plant_reader_(participant, topics.plant(), dds::qos::record(dds::qos::state)),
      stop_reader_(dds::make_reader(participant, topics.stop(), dds::qos::stop)),
      stop_writer_(dds::make_writer(participant, topics.stop(), dds::qos::stop)),
      status_writer_(dds::make_writer(participant, topics.status(), dds::qos::status)),
      status_reader_(dds::make_reader(participant, topics.status(), dds::qos::status)),
      mission_reader_(dds::make_reader(participant, topics.mission(), dds::qos::latched)),
      scenario_file_hash_(scenario_file_hash),
      actuator_reader_(participant, topics.actuator_status(), dds::qos::record(dds::qos::state)),
      waitset_(participant),
      checker_(sc),
      assembler_(static_cast<int>(sc.agents.size()), sc.scheme == scenario::Scheme::dnmpc ? static_cast<int>(sc.agents.size()) : 1,
                 sc.steps(), sc.model == scenario::Model::dynamic) {
  waitset_.attach(true_reader_);
  waitset_.attach(command_reader_);
  waitset_.attach(plan_reader_);
  waitset_.attach(plant_reader_);
  waitset_.attach(stop_reader_);
  for (std::size_t i = 0; i < sc.agents.size(); ++i) index_[static_cast<std::uint32_t>(sc.agents[i].id)] = i;
}

void RunRecord::take() {
  announce();
  take_samples();
  take_statuses();
  take_stops();
  take_mission();
  take_actuators();
  record_complete_cycles();
  announce();
}

// the sim's mission is this one (the same scenario file): a record of another would be wrong throughout
void RunRecord::take_mission() {
  mission_reader_.take_each([&](const coop_Mission& m) {
    if (!checker_.mission(m, scenario_file_hash_) && failure_.empty()) failure_ = "the sim runs another mission: " + checker_.last_reason();
  });
}

// The sim starts the run when the recorder is READY: once this process's readers have matched the sim's true
// states (and plant samples) and every controller's commands and plans. Matching each pair of endpoints takes
// its own discovery (and, with DDS Security, its own handshake); a stream matched late would lose its first
// cycles from the record (seen: the follower's plans of the first 83 cycles, with security on).
void RunRecord::announce() {
  const int controllers = sc_.scheme == scenario::Scheme::dnmpc ? static_cast<int>(sc_.agents.size()) : 1;
  if (!announced_ready_ && dds::matched_publications(true_reader_.handle()) >= 1 &&
      dds::matched_publications(command_reader_.handle()) >= controllers &&
      dds::matched_publications(plan_reader_.handle()) >= controllers &&
      (!dynamic_ || dds::matched_publications(plant_reader_.handle()) >= 1)) {
    dds::write_status(status_writer_, kRecorderName, coop_LIFECYCLE_READY, 0, 0.0, 0, 0, "every stream matched");
    announced_ready_ = true;
  }
  // every stream's cycle 0 is in: the sim may go on (dds::kRecorderHeardFirstCycle)
  const std::size_t streams = 2 * sc_.agents.size() + static_cast<std::size_t>(controllers) + (dynamic_ ? 1 : 0);
  if (announced_ready_ && !announced_first_cycle_ && first_cycle_.size() >= streams) {
    dds::write_status(status_writer_, kRecorderName, coop_LIFECYCLE_RUNNING, 0, 0.0, 0, 0, dds::kRecorderHeardFirstCycle);
    announced_first_cycle_ = true;
  }
  if (announced_ready_ && !announced_finished_ && done()) {
    dds::write_status(status_writer_, kRecorderName, coop_LIFECYCLE_FINISHED, static_cast<std::uint32_t>(steps_), 0.0, 0, 0, "");
    announced_finished_ = true;
  }
}

void RunRecord::take_final_counts() {
  take_statuses();
  take_actuators();
}

void RunRecord::all_ended() {
  take_samples();  // every participant has ended: what it sent is in
  assembler_.all_ended();
  record_complete_cycles();
}

void RunRecord::stop_team(const std::string& reason) {
  dds::write_stop(stop_writer_, kRecorderName, static_cast<std::uint32_t>(assembler_.next_cycle()), reason);
}

void RunRecord::take_actuators() {
  actuator_reader_.take_each([&](const coop_ActuatorStatus& raw) {
    const auto a = checker_.actuator_status(raw);
    if (!a) return;
    if (a->frame_to_state_ms > 0) frame_to_state_ms_.push_back(a->frame_to_state_ms);
    if (a->applied && a->command_to_wire_ms > 0) command_to_wire_ms_.push_back(a->command_to_wire_ms);
    last_actuator_[a->agent_id] = *a;
  });
}

void RunRecord::take_statuses() {  // the participants' counts of dropped samples, the sim's deadline misses
  status_reader_.take_each_with_info([&](const coop_ParticipantStatus& s, const dds_sample_info_t& info) {
    if (checker_.status(s, dds::participant_of(status_reader_.handle(), info.publication_handle))) {
      dropped_by_[dds::text(s.name)] = s.dropped_samples;
      deadline_misses_ = std::max(deadline_misses_, s.deadline_misses);
      if (dds::text(s.name) == kSimName && (s.state == coop_LIFECYCLE_FINISHED || s.state == coop_LIFECYCLE_STOPPED ||
                                            s.state == coop_LIFECYCLE_FAILED))
        sim_ended_ = true;
    }
  });
}

void RunRecord::take_stops() {
  stop_reader_.take_each_with_info([&](const coop_Stop& s, const dds_sample_info_t& info) {
    const auto valid = checker_.stop(s, dds::participant_of(stop_reader_.handle(), info.publication_handle));
    if (!valid) return;
    if (*valid == "finished") finished_ = true;
    else if (failure_.empty()) failure_ = dds::text(s.source) + " stopped the team: " + *valid;
  });
}

// read: the true states, the commands' arrivals and the plans, into the assembler
void RunRecord::take_samples() {
  true_reader_.take_each_with_info([&](const coop_AgentState& raw, const dds_sample_info_t& info) {
    // (the dynamic model's qdot is the joint velocities; what was applied comes with the plant's sample)
    if (const auto s = checker_.state(raw, info.publication_handle)) {
      heard_ = true;
      if (s->cycle == 0) first_cycle_.insert("state " + std::to_string(s->agent_id));
      assembler_.state(s->cycle, index_.at(s->agent_id), s->q, dynamic_ ? Eigen::VectorXd() : s->qdot, s->stamp_s);
    }
  });
  if (dynamic_)
    plant_reader_.take_each_with_info([&](const coop_PlantSample& raw, const dds_sample_info_t& info) {
      const auto p = checker_.plant(raw, info.publication_handle);
      if (!p) return;
      if (p->cycle == 0) first_cycle_.insert("plant");
      run::DynamicSample d;
      d.qd = p->joint_velocities;
      d.object_pose = p->object_pose;
      d.object_velocity = p->object_velocity;
      d.torque = p->torques;
      d.saturated_agents = static_cast<int>(p->saturated_agents);
      d.max_internal_force = p->max_internal_force;
      d.energy_j = p->energy_j;
      d.work_j = p->work_j;
      d.position_residual = p->position_residual;
      d.velocity_residual = p->velocity_residual;
      assembler_.plant(p->cycle, p->applied, std::move(d));
    });
  command_reader_.take_each_with_info([&](const coop_AgentCommand& raw, const dds_sample_info_t& info) {
    if (const auto s = checker_.command(raw, info.publication_handle)) {
      if (s->cycle == 0) first_cycle_.insert("command " + std::to_string(s->agent_id));
      assembler_.command(s->cycle, index_.at(s->agent_id), dds::monotonic_s());
    }
  });
  plan_reader_.take_each_with_info([&](const coop_ObjectPlan& raw, const dds_sample_info_t& info) {
    if (const auto p = checker_.plan(raw, info.publication_handle)) {
      const std::string name = p->agent_id == dds::kCnmpcPlanId ? kCnmpcName : participant_name(static_cast<int>(p->agent_id));
      if (p->cycle == 0) first_cycle_.insert("plan " + name);
      assembler_.plan(p->cycle, {name, p->status, p->source, p->solver, static_cast<int>(p->iterations), p->solve_time_ms,
                                 p->object_poses});
    }
  });
}

// step: record every complete cycle, in order (run::CycleAssembler's rules)
void RunRecord::record_complete_cycles() {
  while (auto c = assembler_.next()) {
    const bool final_cycle = c->cycle == steps_;
    recorder_.record(c->cycle * sc_.sampling_time_s, c->q, c->rates, std::move(c->solves), c->cycle_ms, std::move(c->dynamics));
    if (progress_ && !final_cycle) {
      sim::Progress p;
      p.sim_time_s = (c->cycle + 1) * sc_.sampling_time_s;
      p.duration_s = steps_ * sc_.sampling_time_s;
      p.object_error_m = recorder_.steps().back().object_error_position_m;
      for (const auto& s : recorder_.steps().back().solves) p.last_solve_ms = std::max(p.last_solve_ms, s.solve_time_ms);
      p.wall_time_s = dds::monotonic_s() - start_s_;
      progress_(p);
    }
  }
}

run::Summary RunRecord::summary(const std::string& transport, double wall_time_s, bool devices, const std::string& fault,
                                const std::string& devices_report) {
  run::Summary s = recorder_.summary(transport, wall_time_s);
  if (devices) {
    run::DevicePathSummary d;
    d.frame_to_state_ms = run::stats_of(frame_to_state_ms_);
    d.command_to_wire_ms = run::stats_of(command_to_wire_ms_);
    for (const auto& [id, a] : last_actuator_)
      d.counters.push_back({actuator_name(static_cast<int>(id)),
                            {{"arm_transactions", a.arm_transactions}, {"arm_timeouts", a.arm_timeouts},
                             {"arm_failed_reads", a.arm_failed_reads}, {"arm_bad_checksums", a.arm_bad_checksums},
                             {"arm_resync_bytes", a.arm_resync_bytes}, {"base_transactions", a.base_transactions},
                             {"base_missed_replies", a.base_missed_replies}, {"commands_taken", a.commands_taken},
                             {"commands_rejected", a.commands_rejected}}});
    d.fault = fault;
    std::ifstream report(devices_report);
    if (!devices_report.empty() && report) {
      const auto j = nlohmann::json::parse(report, nullptr, false);
      if (j.is_object()) {
        d.fault_to_stop_s = j.value("fault_to_stop_s", -1.0);
        d.at_rest_after_stop_s = j.value("at_rest_after_stop_s", std::vector<double>{});
      }
    }
    s.device_path = d;
  }
  s.dropped_samples = checker_.dropped();
  if (checker_.dropped() > 0)
    std::fprintf(stderr, "coop: dropped %d invalid samples (last: %s)\n", checker_.dropped(), checker_.last_reason().c_str());
  s.deadline_misses = static_cast<int>(deadline_misses_);
  for (const auto& [name, n] : dropped_by_) s.dropped_samples += static_cast<int>(n);
  return s;
}

}  // namespace coop::dds_run
