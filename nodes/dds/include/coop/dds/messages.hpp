#pragma once
// The topics of one coop domain, their QoS (one place: docs/dds.md has the table), and the C++ views of
// their samples. Every received sample passes SampleChecker before use: sizes, NaN/inf, agent ids the
// scenario knows, cycles that go backwards; a bad sample is dropped and counted, never trusted.
#include <Eigen/Core>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coop/policy/object_plan.hpp"
#include "coop/core/limits.hpp"
#include "coop/core/names.hpp"
#include "coop/dds/dds.hpp"
#include "coop/model/agent.hpp"
#include "coop/scenario/scenario.hpp"

namespace coop::dds {

// the topics carry what a valid scenario can hold (coop.idl's bounds are coop::limits')
static_assert(coop_MAX_DOF == limits::kMaxJoints, "coop.idl MAX_DOF != limits::kMaxJoints");
static_assert(coop_MAX_PLAN_POSES == model::kPoseDim * (limits::kMaxHorizon + 1), "coop.idl MAX_PLAN_POSES");
static_assert(coop_MAX_PLAN_BASES == 3 * (limits::kMaxHorizon + 1), "coop.idl MAX_PLAN_BASES");

constexpr std::uint32_t kCnmpcPlanId = 0xFFFFFFFFu;  ///< ObjectPlan.agent_id of the centralized controller

/// QoS of each topic (docs/dds.md).
namespace qos {
void state(const Qos& q);    ///< reliable, keep-last 32
void command(const Qos& q);  ///< reliable, keep-last 32
void plan(const Qos& q);     ///< reliable, keep-last 32, transient-local
void latched(const Qos& q);  ///< reliable, transient-local, keep-last 1 (Mission)
void stop(const Qos& q);     ///< `latched` with keep-last kStopDepth: a burst of Stops loses none that matters
constexpr int kStopDepth = 64;
void status(const Qos& q);   ///< reliable, transient-local, keep-last 1, automatic liveliness with a 0.2 s lease
/// A recorder's reader of a topic with QoS `base`: keep-all (it is not in the lock-step loop, and a reader that
/// falls behind must not lose samples; memory grows only while it is behind).
Qos record(void (*base)(const Qos&));
/// Commands on the real-time clock: `command` with a deadline of 3 sampling periods (writers offer it, the
/// sim requests it; a robot's stream that goes quiet that long is stopped). Lock-step: plain `command`.
Qos command_for(const scenario::Scenario& scenario);
constexpr int kCommandDeadlinePeriods = 3;
}  // namespace qos

/// A velocity command is held at most this many sampling periods after it arrives (AgentCommand.expiry_s,
/// which the controllers set to this times the sampling period): the NMPC planned its first input for one
/// period, and a late successor must not let the robot run on it (on an overloaded host a command held for
/// the 3-period watchdog drove a joint 0.29 rad past its bound). Half a period of slack for the jitter.
constexpr double kCommandHoldPeriods = 1.5;

/// A bounded IDL string field as text (up to its terminator, or the whole field when it has none).
template <std::size_t N>
std::string text(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}

/// All topics of the domain, created with their QoS.
struct Topics {
  explicit Topics(const Participant& p);
  Topic<coop_AgentState> state;       ///< what the controllers see (with the scenario's measurement noise)
  Topic<coop_AgentState> true_state;  ///< the plant's true state, for the run's record
  Topic<coop_AgentCommand> command;
  Topic<coop_ObjectPlan> plan;
  Topic<coop_Mission> mission;
  Topic<coop_ParticipantStatus> status;
  Topic<coop_Stop> stop;
};

/// A writer and a reader with the topic's QoS.
template <class T>
Writer<T> make_writer(const Participant& p, const Topic<T>& t, void (*set)(const Qos&)) {
  Qos q;
  set(q);
  return Writer<T>(p, t, q);
}
template <class T>
Reader<T> make_reader(const Participant& p, const Topic<T>& t, void (*set)(const Qos&)) {
  Qos q;
  set(q);
  return Reader<T>(p, t, q);
}

struct StateSample {
  std::uint32_t agent_id = 0, cycle = 0;
  double stamp_s = 0.0;
  Eigen::VectorXd q;
  Eigen::VectorXd qdot;  ///< empty, or n: on coop_TrueState, the rate the plant applied over the previous period
};

struct CommandSample {
  std::uint32_t agent_id = 0, cycle = 0;
  double stamp_s = 0.0;
  coop_CommandMode mode = coop_COMMAND_STOP;
  Eigen::VectorXd values;
  double expiry_s = 0.0;  ///< held at most this long after its arrival (s; 0: not to be held)
  std::string sender;
};

struct PlanSample {
  std::uint32_t agent_id = 0, cycle = 0, rank = 0, iterations = 0, shifts = 0;
  std::vector<model::Pose5> object_poses;  ///< k = 0 .. N
  std::vector<Eigen::Vector3d> base_poses;
  ocp::SolveStatus status = ocp::SolveStatus::failed;
  policy::PlanSource source = policy::PlanSource::stopped;
  ocp::SolverKind solver = ocp::SolverKind::ipopt;
  double solve_time_ms = 0.0;
  /// The plan as the next rank uses it.
  policy::ObjectPlan object_plan() const;
};

class SampleChecker {
 public:
  explicit SampleChecker(const scenario::Scenario& scenario);
  std::optional<StateSample> state(const coop_AgentState& s);
  std::optional<CommandSample> command(const coop_AgentCommand& s);
  std::optional<PlanSample> plan(const coop_ObjectPlan& s);
  /// A Stop from a participant of this run (sim, coop, cnmpc, agent-<id>) with a reason; its reason.
  std::optional<std::string> stop(const coop_Stop& s);
  /// A status from a participant of this run.
  bool status(const coop_ParticipantStatus& s);
  int dropped() const { return dropped_; }
  const std::string& last_reason() const { return last_reason_; }

 private:
  bool drop(const std::string& why);
  bool cycle_ok(const std::string& stream, std::uint32_t cycle);
  bool known_participant(const std::string& name) const;
  std::map<std::uint32_t, int> dof_;  // agent id -> n
  int horizon_;
  std::map<std::string, std::uint32_t> last_cycle_;
  int dropped_ = 0;
  std::string last_reason_;
};

void write_state(const Writer<coop_AgentState>& w, std::uint32_t agent_id, std::uint32_t cycle, const Eigen::VectorXd& q,
                 const Eigen::VectorXd& qdot = Eigen::VectorXd());
void write_command(const Writer<coop_AgentCommand>& w, std::uint32_t agent_id, std::uint32_t cycle,
                   const Eigen::VectorXd& rates, const std::string& sender, double expiry_s, bool stop = false);
void write_plan(const Writer<coop_ObjectPlan>& w, std::uint32_t agent_id, std::uint32_t cycle, std::uint32_t rank,
                double sampling_time_s, const policy::ObjectPlan& plan, const policy::SolveReport& report, int shifts);
void write_stop(const Writer<coop_Stop>& w, const std::string& source, std::uint32_t cycle, const std::string& reason);
void write_status(const Writer<coop_ParticipantStatus>& w, const std::string& name, coop_Lifecycle state,
                  std::uint32_t cycle, double last_solve_ms, std::uint32_t fallbacks, std::uint32_t dropped,
                  const std::string& detail, std::uint32_t deadline_misses = 0);

/// FNV-1a of the scenario file's bytes: every participant checks it runs the same mission.
std::uint64_t scenario_hash(const std::string& path);

}  // namespace coop::dds
