// coop-ros2-mirror: coop's topics for ROS 2 (docs/interop.md). ROS 2 cannot read coop's own topics: they have
// no rt/ prefix (ROS lists only rt/<name> topics) and keys (.msg types have none, and a keyed writer never
// matches a keyless reader). This participant takes the mission's samples (read), drops what the participants
// would drop (step: the SampleChecker; a forged sample is not forwarded), and republishes each valid one
// field for field on rt/coop/<name> as coop_msgs::msg::dds_::<Name>_ (write), so that with the coop_msgs
// package (deploy/ros2/coop_msgs) `ros2 topic echo /coop/agent_state` shows it. It publishes nothing on coop's
// own topics and is no member of the team: it ends after it mirrored the mission's Stop (or at SIGTERM).
//   coop-ros2-mirror --scenario FILE --domain ID
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "coop/config/yaml_file.hpp"
#include "coop/core/names.hpp"
#include "coop/dds/observer.hpp"
#include "coop/policy/service_watchdog.hpp"
#include "coop/service/journal_log.hpp"
#include "coop/service/systemd_notify.hpp"
#include "coop_msgs.h"

namespace coop::dds {
template <> inline const dds_topic_descriptor_t& descriptor<coop_msgs_msg_dds__AgentState_>() { return coop_msgs_msg_dds__AgentState__desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_msgs_msg_dds__AgentCommand_>() { return coop_msgs_msg_dds__AgentCommand__desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_msgs_msg_dds__ObjectPlan_>() { return coop_msgs_msg_dds__ObjectPlan__desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_msgs_msg_dds__ParticipantStatus_>() {
  return coop_msgs_msg_dds__ParticipantStatus__desc;
}
template <> inline const dds_topic_descriptor_t& descriptor<coop_msgs_msg_dds__Stop_>() { return coop_msgs_msg_dds__Stop__desc; }
template <> inline const dds_topic_descriptor_t& descriptor<coop_msgs_msg_dds__ActuatorStatus_>() {
  return coop_msgs_msg_dds__ActuatorStatus__desc;
}
}  // namespace coop::dds

namespace {

using namespace coop;
using namespace coop::dds;

/// The ROS 2 topic of a mirror: rt/coop/<ros name>.
std::string ros_topic(const std::string& ros_name) { return "rt/coop/" + ros_name; }

/// Streams: reliable, keep-last 32, volatile (ROS 2's default is reliable, volatile, keep-last 10).
void stream_qos(const Qos& q) { qos::state(q); }
/// Statuses and Stops, keyless here: transient-local with room for every participant's last ones.
void latched_qos(const Qos& q) {
  qos::state(q);
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, qos::kStopDepth);
}

/// One mirror topic and its writer.
template <class T>
struct MirrorTopic {
  MirrorTopic(const Participant& p, const std::string& ros_name, void (*set)(const Qos&))
      : topic(p, ros_topic(ros_name).c_str(), Qos()), writer(make_writer(p, topic, set)) {}
  Topic<T> topic;
  Writer<T> writer;
};

/// A sequence of the mirror that lends the coop sample's values for the write (the sample outlives it).
dds_sequence_double lend(const dds_sequence_double& s) { return {s._length, s._length, s._buffer, false}; }

class Mirror : public SampleSink {
 public:
  explicit Mirror(const Participant& p)
      : agent_state_(p, "agent_state", stream_qos),
        true_state_(p, "true_state", stream_qos),
        command_(p, "agent_command", stream_qos),
        plan_(p, "object_plan", stream_qos),
        status_(p, "participant_status", latched_qos),
        stop_(p, "stop", latched_qos),
        actuator_(p, "actuator_status", stream_qos) {}

  void take(const std::string& topic, const coop_AgentState& s, const std::string& dropped) override {
    if (!forwarded(dropped)) return;
    coop_msgs_msg_dds__AgentState_ m{};
    m.agent_id = s.agent_id, m.cycle = s.cycle, m.stamp_s = s.stamp_s, m.q = lend(s.q), m.qdot = lend(s.qdot), m.flags = s.flags;
    (topic == "coop_TrueState" ? true_state_ : agent_state_).writer.write(m);
  }
  void take(const std::string&, const coop_AgentCommand& s, const std::string& dropped) override {
    if (!forwarded(dropped)) return;
    coop_msgs_msg_dds__AgentCommand_ m{};
    m.agent_id = s.agent_id, m.cycle = s.cycle, m.stamp_s = s.stamp_s, m.mode = static_cast<std::int32_t>(s.mode);
    m.values = lend(s.values), m.expiry_s = s.expiry_s;
    copy_string(m.sender, text(s.sender));
    command_.writer.write(m);
  }
  void take(const std::string&, const coop_ObjectPlan& s, const std::string& dropped) override {
    if (!forwarded(dropped)) return;
    coop_msgs_msg_dds__ObjectPlan_ m{};
    m.agent_id = s.agent_id, m.cycle = s.cycle, m.priority_rank = s.priority_rank, m.sampling_time_s = s.sampling_time_s;
    m.steps = s.steps, m.object_poses = lend(s.object_poses), m.object_velocities = lend(s.object_velocities);
    m.base_poses = lend(s.base_poses);
    copy_string(m.status, text(s.status));
    copy_string(m.source, text(s.source));
    copy_string(m.solver, text(s.solver));
    m.iterations = s.iterations, m.solve_time_ms = s.solve_time_ms, m.shifts = s.shifts;
    plan_.writer.write(m);
  }
  void take(const std::string&, const coop_ParticipantStatus& s, const std::string& dropped) override {
    if (!forwarded(dropped)) return;
    coop_msgs_msg_dds__ParticipantStatus_ m{};
    copy_string(m.name, text(s.name));
    m.state = static_cast<std::int32_t>(s.state), m.last_cycle = s.last_cycle, m.last_solve_ms = s.last_solve_ms;
    m.fallbacks = s.fallbacks, m.dropped_samples = s.dropped_samples, m.deadline_misses = s.deadline_misses;
    copy_string(m.detail, text(s.detail));
    status_.writer.write(m);
  }
  void take(const std::string&, const coop_Stop& s, const std::string& dropped) override {
    if (!forwarded(dropped)) return;
    coop_msgs_msg_dds__Stop_ m{};
    copy_string(m.source, text(s.source));
    m.cycle = s.cycle;
    copy_string(m.reason, text(s.reason));
    stop_.writer.write(m);
    if (!stopped_) spdlog::info("coop-ros2-mirror: the team stopped ({}: {})", text(s.source), text(s.reason));
    stopped_ = true;
  }
  void take(const std::string&, const coop_ActuatorStatus& s, const std::string& dropped) override {
    if (!forwarded(dropped)) return;
    coop_msgs_msg_dds__ActuatorStatus_ m{};
    m.agent_id = s.agent_id, m.state_cycle = s.state_cycle, m.command_cycle = s.command_cycle, m.applied = s.applied;
    m.rates_cycle = s.rates_cycle, m.applied_rates = lend(s.applied_rates), m.stamp_s = s.stamp_s;
    copy_string(m.safety, text(s.safety));
    m.frame_to_state_ms = s.frame_to_state_ms, m.command_to_wire_ms = s.command_to_wire_ms;
    m.arm_transactions = s.arm_transactions, m.arm_timeouts = s.arm_timeouts, m.arm_failed_reads = s.arm_failed_reads;
    m.arm_bad_checksums = s.arm_bad_checksums, m.arm_resync_bytes = s.arm_resync_bytes, m.base_transactions = s.base_transactions;
    m.base_missed_replies = s.base_missed_replies, m.commands_taken = s.commands_taken, m.commands_rejected = s.commands_rejected;
    copy_string(m.detail, text(s.detail));
    actuator_.writer.write(m);
  }

  bool stopped() const { return stopped_; }
  long mirrored() const { return mirrored_; }
  long dropped() const { return dropped_; }
  /// Waits (bounded) until the mirror topics' readers have every sample written.
  void flush(double timeout_s) const {
    for (dds_entity_t w : {agent_state_.writer.handle(), true_state_.writer.handle(), command_.writer.handle(), plan_.writer.handle(),
                           status_.writer.handle(), stop_.writer.handle(), actuator_.writer.handle()})
      dds_wait_for_acks(w, DDS_SECS(1) * timeout_s);
  }

 private:
  bool forwarded(const std::string& dropped) {
    if (!dropped.empty()) {
      if (dropped_++ < 10) spdlog::warn("coop-ros2-mirror: not mirrored: {}", dropped);
      return false;
    }
    ++mirrored_;
    return true;
  }
  MirrorTopic<coop_msgs_msg_dds__AgentState_> agent_state_, true_state_;
  MirrorTopic<coop_msgs_msg_dds__AgentCommand_> command_;
  MirrorTopic<coop_msgs_msg_dds__ObjectPlan_> plan_;
  MirrorTopic<coop_msgs_msg_dds__ParticipantStatus_> status_;
  MirrorTopic<coop_msgs_msg_dds__Stop_> stop_;
  MirrorTopic<coop_msgs_msg_dds__ActuatorStatus_> actuator_;
  bool stopped_ = false;
  long mirrored_ = 0, dropped_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"coop-ros2-mirror: the mission's topics for ROS 2 on rt/coop/<name> (coop_msgs types; docs/interop.md)"};
  std::string scenario_path;
  int domain = 0;
  app.add_option("--scenario", scenario_path, "the mission's scenario file (YAML): its samples are checked as the team checks them")
      ->required();
  app.add_option("--domain", domain, "the mission's DDS domain id (ROS_DOMAIN_ID on the ROS 2 side)")->required()->check(CLI::Range(0, 232));
  CLI11_PARSE(app, argc, argv);
  install_stop_signals();
  service::use_journal_format_when_on_journal();
  scenario::Scenario sc;
  try {
    sc = scenario::load_scenario(scenario_path);
  } catch (const config::FileError& e) {
    for (const auto& p : e.problems()) std::cerr << p.to_string() << "\n";
    return code(ExitCode::bad_input);
  }
  service::SystemdNotifier notifier;  // the coop-ros2-mirror unit: READY, WATCHDOG from the loop, STOPPING
  try {
    notifier = service::SystemdNotifier::from_environment();
  } catch (const std::exception& e) {
    spdlog::error("coop-ros2-mirror: {}", e.what());
    return code(ExitCode::bad_input);
  }
  policy::ServiceWatchdog watchdog(notifier.watchdog_interval_s());
  try {
    Participant participant(static_cast<dds_domainid_t>(domain));
    const Topics topics(participant);
    Observer observer(participant, topics,
                      {"coop_AgentState", "coop_TrueState", "coop_AgentCommand", "coop_ObjectPlan", "coop_ParticipantStatus", "coop_Stop",
                       "coop_ActuatorStatus"},
                      &sc, scenario_hash(scenario_path));
    Mirror mirror(participant);
    spdlog::info("coop-ros2-mirror: mirroring {} on domain {} to rt/coop/*", sc.name, domain);
    if (!notifier.ready("mirroring " + sc.name + " on domain " + std::to_string(domain)))
      spdlog::warn("coop-ros2-mirror: service manager: {}", notifier.last_error());
    double stopped_at = 0.0;
    while (!stop_requested()) {
      const double now = monotonic_s();
      watchdog.progress(now);
      if (watchdog.ping_due(now) && !notifier.watchdog()) spdlog::warn("coop-ros2-mirror: service watchdog: {}", notifier.last_error());
      if (observer.take(mirror) == 0) usleep(2000);
      if (mirror.stopped() && stopped_at == 0.0) stopped_at = monotonic_s();
      if (stopped_at > 0.0 && monotonic_s() > stopped_at + 0.5) break;  // the team's last samples after its Stop
    }
    notifier.stopping(mirror.stopped() ? "the team stopped" : "interrupted");
    mirror.flush(2.0);
    spdlog::info("coop-ros2-mirror: ended: {} samples mirrored, {} not (invalid)", mirror.mirrored(), mirror.dropped());
    return code(ExitCode::ok);
  } catch (const std::exception& e) {
    spdlog::error("coop-ros2-mirror: {}", e.what());
    return code(ExitCode::participant_failed);
  }
}
