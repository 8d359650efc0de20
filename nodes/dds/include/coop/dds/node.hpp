#pragma once
// What every coop participant shares: its command line, the scenario it loads (bad input: exit 2), its
// participant and topics on the run's domain, its status; its exit code is an ExitCode (coop/core/names.hpp).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstring>
#include <functional>
#include <memory>
#include <map>
#include <optional>
#include <string>

#include "coop/policy/service_watchdog.hpp"
#include "coop/service/systemd_notify.hpp"
#include "coop/dds/messages.hpp"

namespace coop::dds {

struct NodeOptions {
  std::string scenario_path;
  std::uint32_t domain = 0;
  int agent_id = -1;  ///< agent nodes only
  double start_timeout_s = 30.0;
  double lockstep_timeout_s = 10.0;  ///< how long a lock-step participant waits for its inputs of one cycle
  double plan_wait_s = -1.0;         ///< agents: how long to wait for the plans of a cycle (< 0: lockstep_timeout)
  double inject_plan_delay_s = 0.0;  ///< fault injection (tests): delay this agent's plan every 10th cycle
  long inject_silence_from = -1;     ///< fault injection (tests): a controller sends no command from this cycle on
  /// DDS Security's files (deploy/security/make-pki.sh; identity: the participant's name); empty: security off
  std::string security_dir;
  /// A controller's command of `cycle` goes out (false from the injected silence on).
  bool sends_command(std::uint32_t cycle) const { return inject_silence_from < 0 || static_cast<long>(cycle) < inject_silence_from; }
};

/// Adds the options every participant has (scenario, domain, start and lock-step timeouts).
void add_common_options(CLI::App& app, NodeOptions& options);
/// Adds a controller's (agent or cnmpc) options: the injected silence.
void add_controller_options(CLI::App& app, NodeOptions& options);
/// Adds an agent's options: the controller's, its id, the plan wait and the injected plan delay.
void add_agent_options(CLI::App& app, NodeOptions& options);

/// The participant's DDS side.
struct NodeContext {
  NodeContext(const std::string& name, const NodeOptions& options);
  std::string name;
  NodeOptions options;
  scenario::Scenario scenario;
  std::uint64_t scenario_hash = 0;
  Participant participant;
  Topics topics;
  Writer<coop_ParticipantStatus> status;
  Reader<coop_Stop> stop_reader;
  Writer<coop_Stop> stop_writer;
  Reader<coop_ParticipantStatus> peer_status;  ///< the other participants' statuses: their liveliness
  SampleChecker checker;
  /// The service manager (a participant run as a systemd unit; inert otherwise) and when to ping its watchdog.
  service::SystemdNotifier notifier = service::SystemdNotifier::from_environment();
  policy::ServiceWatchdog service_watchdog{notifier.watchdog_interval_s()};
  /// The participant's loop turned (stop_received() and report() call it): pings the service watchdog when due.
  void progress();
  /// Publishes the lifecycle state (and counts as progress).
  void report(coop_Lifecycle state, std::uint32_t cycle, const std::string& detail = "", double solve_ms = 0.0,
              std::uint32_t fallbacks = 0);
  std::uint32_t fallbacks = 0;        ///< kept for the final status
  std::uint32_t deadline_misses = 0;  ///< kept for the final status (sim)
  std::uint32_t last_cycle = 0;       ///< the newest cycle reported
  std::string stop_reason;            ///< why the team stopped, once a Stop came or a peer was lost
  /// Publishes the run's Mission (the scenario's name and hash, agents, steps) on a latched writer, returned:
  /// the caller keeps it while the run lasts (a late joiner reads the sample from it).
  Writer<coop_Mission> publish_mission() const;
  /// Waits (bounded by the start timeout) until `ready()` holds, then reports READY. Throws on timeout.
  void wait_until_matched(const std::function<bool()>& ready, const std::string& what);
  /// A Stop sample has arrived (its reason in *reason), or a participant of the run that was seen alive lost
  /// its liveliness (killed, hung, cut off) before the run finished: then this participant broadcasts a Stop
  /// naming it, and *reason says so. Either way the caller stops its robot.
  bool stop_received(std::string* reason = nullptr);
  /// How long to wait for the acknowledgement of a last sample: short once a peer is lost (a dead reader
  /// never acknowledges, and the robots must stop now), else 1 s.
  dds_duration_t ack_timeout() const { return peer_lost_ ? DDS_MSECS(100) : DDS_SECS(1); }
  /// The writers whose every sample the run's recorder must get (a controller's commands and plans): once the
  /// recorder's participant is seen (its status) and its readers matched each of them, this participant
  /// reports READY again with the detail kRecorderMatched (and every status after with no other detail says
  /// it too), and the sim, which waits for that, starts the run.
  /// (A pair of endpoints matches on each side on its own, with DDS Security after its own exchange of
  /// keys: the recorder's reader matched is not this writer matched, and what it writes before goes nowhere.)
  void await_recorder(std::vector<dds_entity_t> writers) { recorded_writers_ = std::move(writers); }

 private:
  std::optional<std::string> lost_peer();
  struct Peer {
    std::string name;
    coop_Lifecycle last_state;  ///< its newest status
  };
  std::map<dds_instance_handle_t, Peer> peer_writers_;  // status writer's publication handle -> participant
  bool finished_ = false;
  bool peer_lost_ = false;
  void report_recorder_match();
  void take_peer_statuses();
  std::vector<dds_entity_t> recorded_writers_;
  dds_instance_handle_t recorder_status_writer_ = 0;  // the recorder's status writer, once a status came from it
  std::optional<dds_guid_t> recorder_;                // the recorder's participant
  bool recorder_matched_ = false;
};

/// What every controller (agent or cnmpc) reads and writes, and the waitset that wakes it.
struct ControllerEndpoints {
  explicit ControllerEndpoints(NodeContext& ctx);
  Reader<coop_AgentState> state_reader;
  Writer<coop_AgentCommand> command_writer;
  Writer<coop_ObjectPlan> plan_writer;
  Writer<coop_Stop>& stop_writer;  ///< the NodeContext's
  WaitSet waitset;  ///< wakes on states and Stops
};

/// A controller's READY status detail once the recorder's readers matched its writers (NodeContext::await_recorder).
inline const std::string kRecorderMatched = "recorder matched";
/// The recorder's status detail once it has every stream's sample of cycle 0 (the true states, each robot's
/// command, each controller's plan, the dynamic plant's sample): the sim goes on to cycle 1 only then. A
/// match is not yet a path: with DDS Security a reader matched before its keys arrived lost a writer's first
/// 31 samples (the writer's history then held only the newest 32).
inline const std::string kRecorderHeardFirstCycle = "recorder heard cycle 0";

int matched_subscriptions(dds_entity_t writer);
int matched_publications(dds_entity_t reader);

/// Parses the command line: -1 to go on, else the exit code (0 for --help, 2 for a bad option).
int parse_command_line(CLI::App& app, int argc, char** argv);

/// A participant's configuration file read with `load` (which throws config::FileError): on a bad file every
/// problem is logged and none returned (the participant then exits ExitCode::bad_input).
template <class Load>
auto load_configuration(const std::string& who, const std::string& path, Load load) -> std::optional<decltype(load(path))> {
  try {
    return load(path);
  } catch (const config::FileError& e) {
    for (const auto& p : e.problems()) spdlog::error("{}: {}", who, p.to_string());
    return std::nullopt;
  }
}

/// Runs `body` with the scenario-loading, DDS and signal handling of a participant; returns the exit code.
int run_node(const std::string& name, const NodeOptions& options, const std::function<ExitCode(NodeContext&)>& body);

}  // namespace coop::dds
