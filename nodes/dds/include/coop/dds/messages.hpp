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
static_assert(coop_MAX_TEAM_VALUES == limits::kMaxJoints * limits::kMaxAgents, "coop.idl MAX_TEAM_VALUES");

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
void rearm(const Qos& q);    ///< reliable, volatile, keep-last 8: an operator's re-arm counts when it is sent, not later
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
/// The mission's topics, each created when first asked for: under DDS Security's access control a participant
/// may create only the topics its permissions grant (docs/security.md).
class Topics {
 public:
  explicit Topics(const Participant& p) : participant_(p) {}
  const Topic<coop_AgentState>& state() const;       ///< what the controllers see (with the scenario's measurement noise)
  const Topic<coop_AgentState>& true_state() const;  ///< the plant's true state, for the run's record
  const Topic<coop_PlantSample>& plant() const;      ///< the dynamic plant's own sample, for the run's record
  const Topic<coop_AgentCommand>& command() const;
  const Topic<coop_ObjectPlan>& plan() const;
  const Topic<coop_Mission>& mission() const;
  const Topic<coop_ParticipantStatus>& status() const;
  const Topic<coop_Stop>& stop() const;
  const Topic<coop_MocapFrame>& mocap() const;                ///< coop-mocap's frames: the device path's cycle clock
  const Topic<coop_ActuatorStatus>& actuator_status() const;  ///< each actuator's cycle: what it applied, latencies, counters
  const Topic<coop_Rearm>& rearm() const;

 private:
  const Participant& participant_;
  mutable std::optional<Topic<coop_AgentState>> state_, true_state_;
  mutable std::optional<Topic<coop_PlantSample>> plant_;
  mutable std::optional<Topic<coop_AgentCommand>> command_;
  mutable std::optional<Topic<coop_ObjectPlan>> plan_;
  mutable std::optional<Topic<coop_Mission>> mission_;
  mutable std::optional<Topic<coop_ParticipantStatus>> status_;
  mutable std::optional<Topic<coop_Stop>> stop_;
  mutable std::optional<Topic<coop_MocapFrame>> mocap_;
  mutable std::optional<Topic<coop_ActuatorStatus>> actuator_status_;
  mutable std::optional<Topic<coop_Rearm>> rearm_;
};

/// AgentState.flags of an actuator's state (bit 0 is the simulated plant's noise flag).
enum AgentStateFlag : std::uint32_t {
  kFlagNoise = 1u << 0,
  kFlagStaleCommand = 1u << 1,
  kFlagUntracked = 1u << 2,
  kFlagServoError = 1u << 3,
  kFlagLinkFault = 1u << 4,
  kFlagEstop = 1u << 5,
};

/// Rearm.agent_id for every robot.
constexpr std::uint32_t kEveryRobot = 0xFFFFFFFFu;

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
  Eigen::VectorXd qdot;  ///< kinematic: empty, or n: on coop_TrueState, the rate the plant applied over the previous
                         ///< period; dynamic: n, the joint velocities
};

struct CommandSample {
  std::uint32_t agent_id = 0, cycle = 0;
  double stamp_s = 0.0;
  coop_CommandMode mode = coop_COMMAND_STOP;
  Eigen::VectorXd values;  ///< the input (VELOCITY, ACCELERATION; a dynamic STOP's braking input); zero for a kinematic STOP
  bool carries_values = false;  ///< false: a STOP without values (the plant brakes by its own rule)
  double expiry_s = 0.0;  ///< held at most this long after its arrival (s; 0: not to be held)
  std::string sender;
};

struct PlanSample {
  std::uint32_t agent_id = 0, cycle = 0, rank = 0, iterations = 0, shifts = 0;
  std::vector<model::Pose5> object_poses;  ///< k = 0 .. N
  std::vector<model::Pose5> object_velocities;  ///< k = 0 .. N (the dynamic model), else empty
  std::vector<Eigen::Vector3d> base_poses;
  ocp::SolveStatus status = ocp::SolveStatus::failed;
  policy::PlanSource source = policy::PlanSource::stopped;
  ocp::SolverKind solver = ocp::SolverKind::ipopt;
  double solve_time_ms = 0.0;
  /// The plan as the next rank uses it.
  policy::ObjectPlan object_plan() const;
};

/// The dynamic plant's sample of one cycle (coop_PlantSample), per agent in the scenario's order.
struct PlantSampleView {
  std::uint32_t cycle = 0;
  double stamp_s = 0.0;
  model::Pose5 object_pose = model::Pose5::Zero(), object_velocity = model::Pose5::Zero();
  std::vector<Eigen::VectorXd> joint_velocities, applied, torques;  ///< applied: empty at cycle 0
  std::uint32_t saturated_agents = 0;
  double max_internal_force = 0.0, energy_j = 0.0, work_j = 0.0, position_residual = 0.0, velocity_residual = 0.0;
};

/// The mode of a controller's command for `scenario`'s model: VELOCITY (kinematic) or ACCELERATION
/// (dynamic), or STOP.
coop_CommandMode command_mode(const scenario::Scenario& scenario, bool stop);

/// One body of a motion-capture frame.
struct BodySample {
  std::string name;
  bool tracked = false;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< body -> world
  double yaw_rad() const;                                  ///< atan2(R21, R11)
};

struct MocapSample {
  std::uint32_t cycle = 0, frame_number = 0, first_frame = 0, frames_per_cycle = 1;
  double stamp_s = 0.0;
  std::vector<BodySample> bodies;
  const BodySample* body(const std::string& name) const;
};

struct ActuatorStatusSample {
  std::uint32_t agent_id = 0, state_cycle = 0, command_cycle = 0, rates_cycle = 0;
  bool applied = false;
  Eigen::VectorXd applied_rates;  ///< the mean of the rates on the wire over rates_cycle (empty: none yet)
  double stamp_s = 0.0, frame_to_state_ms = 0.0, command_to_wire_ms = 0.0;
  std::string safety, detail;
  std::uint64_t arm_transactions = 0, arm_timeouts = 0, arm_failed_reads = 0, arm_bad_checksums = 0, arm_resync_bytes = 0,
                base_transactions = 0, base_missed_replies = 0, commands_taken = 0, commands_rejected = 0;
};

/// Which writer sent a sample (the sample info's publication_handle); kUnknownWriter: not said (no binding).
using WriterId = std::uint64_t;
constexpr WriterId kUnknownWriter = 0;
/// The participant of the writer of a sample `reader` took (its instance handle in this process), for the
/// samples whose source is a participant's name (statuses, Stops); kUnknownWriter when it cannot be told.
WriterId participant_of(dds_entity_t reader, dds_instance_handle_t publication);

class SampleChecker {
 public:
  explicit SampleChecker(const scenario::Scenario& scenario);
  /// Besides each sample's content, two rules against well-formed forgeries (without DDS Security any process
  /// on the network can publish): each stream (a robot's states, commands or plans, the motion capture, a
  /// participant's Stops) belongs to the writer that first published it in this mission, and a sample from
  /// any other writer is dropped; and no state, command or plan may be more than cycle_window() cycles ahead
  /// of the newest cycle accepted (a far-future cycle would make every real one after it look old).
  std::optional<StateSample> state(const coop_AgentState& s, WriterId writer = kUnknownWriter);
  std::optional<CommandSample> command(const coop_AgentCommand& s, WriterId writer = kUnknownWriter);
  std::optional<PlanSample> plan(const coop_ObjectPlan& s, WriterId writer = kUnknownWriter);
  /// The dynamic model's plant sample: sizes by the scenario's agents (and the input each is commanded),
  /// finite values, non-negative scalars, cycles not backwards. A kinematic scenario has none.
  std::optional<PlantSampleView> plant(const coop_PlantSample& s, WriterId writer = kUnknownWriter);
  /// A Stop from a participant of this run (sim, coop, cnmpc, agent-<id>) or an operator ("operator:<name>",
  /// an e-stop from outside the team) with a reason; its reason. Given
  /// the participant that sent it (participant_of), a Stop in the name of a participant whose statuses came
  /// from another is dropped (a Stop from a source not yet seen is taken: a Stop only ever stops the team).
  std::optional<std::string> stop(const coop_Stop& s, WriterId participant = kUnknownWriter);
  /// A status from a participant of this run; given the participant that sent it, a name belongs to the
  /// participant that first reported it in this mission (a status in its name from another is dropped).
  bool status(const coop_ParticipantStatus& s, WriterId participant = kUnknownWriter);
  /// A motion-capture frame: named bodies (each once), finite values, a rotation matrix, a tracked body's
  /// position within 1 km; its cycle consistent with its frame numbers and not backwards.
  std::optional<MocapSample> mocap(const coop_MocapFrame& s, WriterId writer = kUnknownWriter);
  std::optional<ActuatorStatusSample> actuator_status(const coop_ActuatorStatus& s);
  /// The mission a participant publishes: this scenario's (the FNV-1a hash of its file: scenario_hash), its
  /// agents and steps.
  bool mission(const coop_Mission& s, std::uint64_t scenario_file_hash);
  /// A re-arm for a robot of this run (or every robot).
  bool rearm(const coop_Rearm& s);
  /// How far ahead of the newest accepted cycle a state, command or plan may be: twice the horizon, at least
  /// 20 cycles (a plan is never ahead of its cycle; real-time streams lose a few samples).
  std::uint32_t cycle_window() const { return window_; }
  /// Samples dropped because a second writer sent them (included in dropped()).
  int foreign_writer_drops() const { return foreign_; }
  int dropped() const { return dropped_; }
  const std::string& last_reason() const { return last_reason_; }

 private:
  bool drop(const std::string& why);
  /// The stream's rules: its writer, the window (`windowed`), not backwards.
  bool cycle_ok(const std::string& stream, std::uint32_t cycle, WriterId writer, bool windowed);
  bool owned(const std::string& stream, WriterId writer);
  bool known_participant(const std::string& name) const;
  std::string mission_name_;
  std::uint32_t mission_steps_;
  std::map<std::uint32_t, int> dof_;  // agent id -> n
  std::vector<int> dofs_, inputs_;     // in the scenario's order: n_i, and the size of the input it is commanded
  std::map<std::uint32_t, int> input_;  // agent id -> the size of its command's values
  bool dynamic_;
  int horizon_;
  std::map<std::string, std::uint32_t> last_cycle_;
  std::map<std::string, WriterId> owner_;  // stream -> the writer that first published it
  std::uint32_t window_;
  std::uint32_t newest_ = 0;  // the newest cycle of a state, command or plan accepted
  int foreign_ = 0;
  int dropped_ = 0;
  std::string last_reason_;
};

void write_state(const Writer<coop_AgentState>& w, std::uint32_t agent_id, std::uint32_t cycle, const Eigen::VectorXd& q,
                 const Eigen::VectorXd& qdot = Eigen::VectorXd(), std::uint32_t flags = 0);
void write_command(const Writer<coop_AgentCommand>& w, std::uint32_t agent_id, std::uint32_t cycle,
                   const Eigen::VectorXd& values, const std::string& sender, double expiry_s,
                   coop_CommandMode mode = coop_COMMAND_VELOCITY);
void write_plan(const Writer<coop_ObjectPlan>& w, std::uint32_t agent_id, std::uint32_t cycle, std::uint32_t rank,
                double sampling_time_s, const policy::ObjectPlan& plan, const policy::SolveReport& report, int shifts);
void write_plant_sample(const Writer<coop_PlantSample>& w, const PlantSampleView& s);
void write_stop(const Writer<coop_Stop>& w, const std::string& source, std::uint32_t cycle, const std::string& reason);
void write_status(const Writer<coop_ParticipantStatus>& w, const std::string& name, coop_Lifecycle state,
                  std::uint32_t cycle, double last_solve_ms, std::uint32_t fallbacks, std::uint32_t dropped,
                  const std::string& detail, std::uint32_t deadline_misses = 0);

void write_mocap(const Writer<coop_MocapFrame>& w, const MocapSample& frame);
void write_actuator_status(const Writer<coop_ActuatorStatus>& w, const ActuatorStatusSample& s);

/// FNV-1a of the scenario file's bytes: every participant checks it runs the same mission.
std::uint64_t scenario_hash(const std::string& path);

}  // namespace coop::dds
