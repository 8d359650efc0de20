#include "echo.hpp"

#include <unistd.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "coop/config/yaml_file.hpp"
#include "coop/core/names.hpp"
#include "coop/dds/observer.hpp"

namespace coop::echo {
namespace {

using nlohmann::json;

json values(const dds_sequence_double& s) { return json(std::vector<double>(s._buffer, s._buffer + s._length)); }
template <std::size_t N>
json values(const double (&a)[N]) {
  return json(std::vector<double>(a, a + N));
}

// Each type's fields by their IDL names (enums as their numbers, strings up to their terminator).
json fields(const coop_AgentState& s) {
  return {{"agent_id", s.agent_id}, {"cycle", s.cycle}, {"stamp_s", s.stamp_s}, {"q", values(s.q)},
          {"qdot", values(s.qdot)}, {"flags", s.flags}};
}
json fields(const coop_AgentCommand& s) {
  return {{"agent_id", s.agent_id}, {"cycle", s.cycle},           {"stamp_s", s.stamp_s}, {"mode", static_cast<int>(s.mode)},
          {"values", values(s.values)}, {"expiry_s", s.expiry_s}, {"sender", dds::text(s.sender)}};
}
json fields(const coop_ObjectPlan& s) {
  return {{"agent_id", s.agent_id},
          {"cycle", s.cycle},
          {"priority_rank", s.priority_rank},
          {"sampling_time_s", s.sampling_time_s},
          {"steps", s.steps},
          {"object_poses", values(s.object_poses)},
          {"object_velocities", values(s.object_velocities)},
          {"base_poses", values(s.base_poses)},
          {"status", dds::text(s.status)},
          {"source", dds::text(s.source)},
          {"solver", dds::text(s.solver)},
          {"iterations", s.iterations},
          {"solve_time_ms", s.solve_time_ms},
          {"shifts", s.shifts}};
}
json fields(const coop_PlantSample& s) {
  return {{"cycle", s.cycle},
          {"stamp_s", s.stamp_s},
          {"object_pose", values(s.object_pose)},
          {"object_velocity", values(s.object_velocity)},
          {"joint_velocities", values(s.joint_velocities)},
          {"applied", values(s.applied)},
          {"torques", values(s.torques)},
          {"saturated_agents", s.saturated_agents},
          {"max_internal_force", s.max_internal_force},
          {"energy_j", s.energy_j},
          {"work_j", s.work_j},
          {"position_residual", s.position_residual},
          {"velocity_residual", s.velocity_residual}};
}
json fields(const coop_Mission& s) {
  return {{"scenario_name", dds::text(s.scenario_name)}, {"scenario_hash", s.scenario_hash}, {"agents", s.agents}, {"steps", s.steps}};
}
json fields(const coop_ParticipantStatus& s) {
  return {{"name", dds::text(s.name)},         {"state", static_cast<int>(s.state)},
          {"last_cycle", s.last_cycle},        {"last_solve_ms", s.last_solve_ms},
          {"fallbacks", s.fallbacks},          {"dropped_samples", s.dropped_samples},
          {"deadline_misses", s.deadline_misses}, {"detail", dds::text(s.detail)}};
}
json fields(const coop_MocapFrame& s) {
  json bodies = json::array();
  for (std::uint32_t i = 0; i < s.bodies._length; ++i) {
    const coop_BodyPose& b = s.bodies._buffer[i];
    bodies.push_back({{"name", dds::text(b.name)}, {"tracked", b.tracked}, {"position", values(b.position)}, {"rotation", values(b.rotation)}});
  }
  return {{"cycle", s.cycle},
          {"frame_number", s.frame_number},
          {"first_frame", s.first_frame},
          {"frames_per_cycle", s.frames_per_cycle},
          {"stamp_s", s.stamp_s},
          {"bodies", bodies}};
}
json fields(const coop_ActuatorStatus& s) {
  return {{"agent_id", s.agent_id},
          {"state_cycle", s.state_cycle},
          {"command_cycle", s.command_cycle},
          {"applied", s.applied},
          {"rates_cycle", s.rates_cycle},
          {"applied_rates", values(s.applied_rates)},
          {"stamp_s", s.stamp_s},
          {"safety", dds::text(s.safety)},
          {"frame_to_state_ms", s.frame_to_state_ms},
          {"command_to_wire_ms", s.command_to_wire_ms},
          {"arm_transactions", s.arm_transactions},
          {"arm_timeouts", s.arm_timeouts},
          {"arm_failed_reads", s.arm_failed_reads},
          {"arm_bad_checksums", s.arm_bad_checksums},
          {"arm_resync_bytes", s.arm_resync_bytes},
          {"base_transactions", s.base_transactions},
          {"base_missed_replies", s.base_missed_replies},
          {"commands_taken", s.commands_taken},
          {"commands_rejected", s.commands_rejected},
          {"detail", dds::text(s.detail)}};
}
json fields(const coop_Rearm& s) { return {{"agent_id", s.agent_id}, {"operator_name", dds::text(s.operator_name)}}; }
json fields(const coop_Stop& s) { return {{"source", dds::text(s.source)}, {"cycle", s.cycle}, {"reason", dds::text(s.reason)}}; }

/// Prints each sample as a JSON line: {topic, sample, valid: true | dropped: why} (valid/dropped when checked).
class JsonLines : public dds::SampleSink {
 public:
  explicit JsonLines(bool checked) : checked_(checked) {}
  void take(const std::string& t, const coop_AgentState& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_AgentCommand& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_ObjectPlan& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_PlantSample& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_Mission& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_ParticipantStatus& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_Stop& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_MocapFrame& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_ActuatorStatus& s, const std::string& d) override { print(t, fields(s), d); }
  void take(const std::string& t, const coop_Rearm& s, const std::string& d) override { print(t, fields(s), d); }

  long dropped() const { return dropped_; }
  const std::string& last_dropped() const { return last_dropped_; }

 private:
  void print(const std::string& topic, json sample, const std::string& dropped) {
    json line = {{"topic", topic}, {"sample", std::move(sample)}};
    if (checked_) {
      if (dropped.empty()) {
        line["valid"] = true;
      } else {
        line["dropped"] = dropped;
        ++dropped_;
        last_dropped_ = dropped;
      }
    }
    std::cout << line.dump() << '\n' << std::flush;
  }
  bool checked_;
  long dropped_ = 0;
  std::string last_dropped_;
};

}  // namespace

int echo(const Options& o) {
  dds::install_stop_signals();
  if (const std::string wrong = dds::Observer::unknown_topic(o.topics); !wrong.empty()) {  // before joining the domain
    std::cerr << "coop echo: " << wrong << "\n";
    return code(ExitCode::bad_input);
  }
  std::optional<scenario::Scenario> sc;
  std::uint64_t mission_hash = 0;
  if (!o.scenario_path.empty()) {
    try {
      sc = scenario::load_scenario(o.scenario_path);
    } catch (const config::FileError& e) {
      for (const auto& p : e.problems()) std::cerr << p.to_string() << "\n";
      return code(ExitCode::bad_input);
    }
    mission_hash = dds::scenario_hash(o.scenario_path);
  }
  dds::Participant participant(static_cast<dds_domainid_t>(o.domain), dds::Security::in(o.security_dir, kRecorderName));
  const dds::Topics topics(participant);
  // under DDS Security the identity coop may read only its grant's topics (docs/security.md): by default those
  const std::vector<std::string> granted = {"coop_AgentState",  "coop_TrueState", "coop_AgentCommand",      "coop_ObjectPlan",
                                            "coop_PlantSample", "coop_Mission",   "coop_ParticipantStatus", "coop_Stop",
                                            "coop_ActuatorStatus"};
  const auto& wanted = o.topics.empty() && !o.security_dir.empty() ? granted : o.topics;
  dds::Observer observer(participant, topics, wanted, sc ? &*sc : nullptr, mission_hash);
  JsonLines out(sc.has_value());
  const double end = o.seconds > 0.0 ? dds::monotonic_s() + o.seconds : 0.0;
  long printed = 0;
  while (!dds::stop_requested() && (end == 0.0 || dds::monotonic_s() < end) && (o.count == 0 || printed < o.count)) {
    const long taken = observer.take(out);
    printed += taken;
    if (taken == 0) usleep(2000);
  }
  // the count, as the participants count what they drop (on stderr: stdout is the samples)
  if (sc)
    std::cerr << "coop echo: " << printed << " samples, " << out.dropped() << " dropped"
              << (out.dropped() ? " (last: " + out.last_dropped() + ")" : std::string()) << "\n";
  else
    std::cerr << "coop echo: " << printed << " samples\n";
  return code(ExitCode::ok);
}

}  // namespace coop::echo
