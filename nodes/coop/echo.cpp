#include "echo.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <functional>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "coop/config/yaml_file.hpp"
#include "coop/core/names.hpp"
#include "coop/dds/messages.hpp"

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

/// One topic's reader and how its samples are printed and checked.
class Echoed {
 public:
  virtual ~Echoed() = default;
  /// Prints every sample that came; how many.
  virtual long take() = 0;
};

template <class T>
class EchoedTopic : public Echoed {
 public:
  /// Why the participants would drop a sample (empty: they take it), given its writer and the writer's participant.
  using Check = std::function<std::string(const T&, dds::WriterId writer, dds::WriterId participant)>;
  EchoedTopic(const dds::Participant& p, const dds::Topic<T>& topic, void (*qos)(const dds::Qos&), std::string name, Check check)
      : reader_(p, topic, dds::qos::record(qos)), name_(std::move(name)), check_(std::move(check)) {}

  long take() override {
    return reader_.take_each_with_info([&](const T& s, const dds_sample_info_t& info) {
      json line = {{"topic", name_}, {"sample", fields(s)}};
      if (check_) {
        const std::string dropped = check_(s, info.publication_handle, dds::participant_of(reader_.handle(), info.publication_handle));
        if (dropped.empty())
          line["valid"] = true;
        else
          line["dropped"] = dropped;
      }
      std::cout << line.dump() << '\n' << std::flush;
    });
  }

 private:
  dds::Reader<T> reader_;
  std::string name_;
  Check check_;
};

}  // namespace

const std::vector<std::string>& topic_names() {
  static const std::vector<std::string> names = {"coop_AgentState",  "coop_TrueState",        "coop_AgentCommand", "coop_ObjectPlan",
                                                 "coop_PlantSample", "coop_Mission",          "coop_ParticipantStatus",
                                                 "coop_Stop",        "coop_MocapFrame",       "coop_ActuatorStatus", "coop_Rearm"};
  return names;
}

int echo(const Options& o) {
  dds::install_stop_signals();
  for (const auto& t : o.topics)
    if (std::find(topic_names().begin(), topic_names().end(), t) == topic_names().end()) {
      std::cerr << "coop echo: unknown topic '" << t << "' (known: ";
      for (const auto& n : topic_names()) std::cerr << n << (n == topic_names().back() ? ")\n" : ", ");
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
  // one checker per topic, as each participant has its own (a state and a true state of one robot are two streams)
  std::vector<std::unique_ptr<dds::SampleChecker>> checkers;
  std::vector<std::unique_ptr<Echoed>> echoed;
  using dds::SampleChecker;
  using dds::WriterId;
  // `taken(checker, sample, writer, participant)`: whether the participants take it (the checker says why not)
  auto add = [&](const std::string& name, const auto& topic, void (*qos)(const dds::Qos&), auto taken) {
    if (!o.topics.empty() && std::find(o.topics.begin(), o.topics.end(), name) == o.topics.end()) return;
    using T = typename std::decay_t<decltype(topic)>::Sample;
    typename EchoedTopic<T>::Check check;
    if (sc) {
      checkers.push_back(std::make_unique<SampleChecker>(*sc));
      SampleChecker* c = checkers.back().get();
      check = [c, taken](const T& s, WriterId w, WriterId p) { return taken(*c, s, w, p) ? std::string() : c->last_reason(); };
    }
    echoed.push_back(std::make_unique<EchoedTopic<T>>(participant, topic, qos, name, check));
  };
  add("coop_AgentState", topics.state(), dds::qos::state,
      [](SampleChecker& c, const coop_AgentState& s, WriterId w, WriterId) { return c.state(s, w).has_value(); });
  add("coop_TrueState", topics.true_state(), dds::qos::state,
      [](SampleChecker& c, const coop_AgentState& s, WriterId w, WriterId) { return c.state(s, w).has_value(); });
  add("coop_AgentCommand", topics.command(), dds::qos::command,
      [](SampleChecker& c, const coop_AgentCommand& s, WriterId w, WriterId) { return c.command(s, w).has_value(); });
  add("coop_ObjectPlan", topics.plan(), dds::qos::plan,
      [](SampleChecker& c, const coop_ObjectPlan& s, WriterId w, WriterId) { return c.plan(s, w).has_value(); });
  add("coop_PlantSample", topics.plant(), dds::qos::state,
      [](SampleChecker& c, const coop_PlantSample& s, WriterId w, WriterId) { return c.plant(s, w).has_value(); });
  add("coop_Mission", topics.mission(), dds::qos::latched,
      [mission_hash](SampleChecker& c, const coop_Mission& s, WriterId, WriterId) { return c.mission(s, mission_hash); });
  add("coop_ParticipantStatus", topics.status(), dds::qos::status,
      [](SampleChecker& c, const coop_ParticipantStatus& s, WriterId, WriterId p) { return c.status(s, p); });
  add("coop_Stop", topics.stop(), dds::qos::stop,
      [](SampleChecker& c, const coop_Stop& s, WriterId, WriterId p) { return c.stop(s, p).has_value(); });
  add("coop_MocapFrame", topics.mocap(), dds::qos::state,
      [](SampleChecker& c, const coop_MocapFrame& s, WriterId w, WriterId) { return c.mocap(s, w).has_value(); });
  add("coop_ActuatorStatus", topics.actuator_status(), dds::qos::state,
      [](SampleChecker& c, const coop_ActuatorStatus& s, WriterId, WriterId) { return c.actuator_status(s).has_value(); });
  add("coop_Rearm", topics.rearm(), dds::qos::rearm,
      [](SampleChecker& c, const coop_Rearm& s, WriterId, WriterId) { return c.rearm(s); });

  const double end = o.seconds > 0.0 ? dds::monotonic_s() + o.seconds : 0.0;
  long printed = 0;
  while (!dds::stop_requested() && (end == 0.0 || dds::monotonic_s() < end) && (o.count == 0 || printed < o.count)) {
    long taken = 0;
    for (auto& e : echoed) taken += e->take();
    printed += taken;
    if (taken == 0) usleep(2000);
  }
  return code(ExitCode::ok);
}

}  // namespace coop::echo
