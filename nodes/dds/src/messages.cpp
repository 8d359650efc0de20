#include "coop/dds/messages.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

namespace coop::dds {

namespace qos {
void state(const Qos& q) {
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 32);
}
void command(const Qos& q) { state(q); }
void plan(const Qos& q) {
  state(q);
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);  // a follower that matches late still gets the plan
}
void latched(const Qos& q) {
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
}
void stop(const Qos& q) {
  latched(q);
  // Stop has no key: with depth 1 each Stop would replace the last one not yet taken, and a burst (forged
  // ones, or two real ones at once) could push "finished" out before a participant read it (seen in CI)
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kStopDepth);
}
void status(const Qos& q) {
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);  // a late joiner learns who is ready
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  // a lost participant is noticed within the lease: 0.2 s, two sampling periods of the thesis' 0.1 s
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(200));
}
void rearm(const Qos& q) {
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 8);
}
Qos record(void (*base)(const Qos&)) {
  Qos q;
  base(q);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  return q;
}
Qos command_for(const scenario::Scenario& sc) {
  Qos q;
  command(q);
  if (sc.simulation.clock == scenario::Clock::realtime)
    dds_qset_deadline(q.get(), static_cast<dds_duration_t>(kCommandDeadlinePeriods * sc.sampling_time_s * 1e9));
  return q;
}
}  // namespace qos

namespace {
Qos topic_qos(void (*set)(const Qos&)) {
  Qos q;
  set(q);
  return q;
}

template <class T>
const Topic<T>& topic(std::optional<Topic<T>>& slot, const Participant& p, const char* name, void (*set)(const Qos&)) {
  if (!slot) slot.emplace(p, name, topic_qos(set));
  return *slot;
}
}  // namespace

const Topic<coop_AgentState>& Topics::state() const { return topic(state_, participant_, "coop_AgentState", qos::state); }
const Topic<coop_AgentState>& Topics::true_state() const { return topic(true_state_, participant_, "coop_TrueState", qos::state); }
const Topic<coop_PlantSample>& Topics::plant() const { return topic(plant_, participant_, "coop_PlantSample", qos::state); }
const Topic<coop_AgentCommand>& Topics::command() const { return topic(command_, participant_, "coop_AgentCommand", qos::command); }
const Topic<coop_ObjectPlan>& Topics::plan() const { return topic(plan_, participant_, "coop_ObjectPlan", qos::plan); }
const Topic<coop_Mission>& Topics::mission() const { return topic(mission_, participant_, "coop_Mission", qos::latched); }
const Topic<coop_ParticipantStatus>& Topics::status() const {
  return topic(status_, participant_, "coop_ParticipantStatus", qos::status);
}
const Topic<coop_Stop>& Topics::stop() const { return topic(stop_, participant_, "coop_Stop", qos::stop); }
const Topic<coop_MocapFrame>& Topics::mocap() const { return topic(mocap_, participant_, "coop_MocapFrame", qos::state); }
const Topic<coop_ActuatorStatus>& Topics::actuator_status() const {
  return topic(actuator_status_, participant_, "coop_ActuatorStatus", qos::state);
}
const Topic<coop_Rearm>& Topics::rearm() const { return topic(rearm_, participant_, "coop_Rearm", qos::rearm); }

policy::ObjectPlan PlanSample::object_plan() const {
  policy::ObjectPlan p;
  p.agent_id = static_cast<int>(agent_id);
  p.priority_rank = static_cast<int>(rank);
  p.object_poses = object_poses;
  p.object_velocities = object_velocities;
  p.base_poses = base_poses;
  return p;
}

coop_CommandMode command_mode(const scenario::Scenario& sc, bool stop) {
  if (stop) return coop_COMMAND_STOP;
  return sc.model == scenario::Model::dynamic ? coop_COMMAND_ACCELERATION : coop_COMMAND_VELOCITY;
}

SampleChecker::SampleChecker(const scenario::Scenario& sc)
    : mission_name_(sc.name), mission_steps_(static_cast<std::uint32_t>(sc.steps())), dynamic_(sc.model == scenario::Model::dynamic), horizon_(sc.horizon), window_(static_cast<std::uint32_t>(std::max(2 * sc.horizon, 20))) {
  const bool object_input = dynamic_ && sc.scheme == scenario::Scheme::cnmpc;  // the object's acceleration
  for (const auto& a : sc.agents) {
    dof_[static_cast<std::uint32_t>(a.id)] = a.dof();
    input_[static_cast<std::uint32_t>(a.id)] = object_input ? model::kPoseDim : a.dof();
    dofs_.push_back(a.dof());
    inputs_.push_back(object_input ? model::kPoseDim : a.dof());
  }
}

bool SampleChecker::drop(const std::string& why) {
  ++dropped_;
  last_reason_ = why;
  return false;
}

bool SampleChecker::owned(const std::string& stream, WriterId writer) {
  if (writer == kUnknownWriter) return true;
  const auto [it, first] = owner_.emplace(stream, writer);
  if (first || it->second == writer) return true;
  ++foreign_;
  return drop(stream + ": from a second writer (the stream belongs to the writer that first published it in this mission)");
}

bool SampleChecker::cycle_ok(const std::string& stream, std::uint32_t cycle, WriterId writer, bool windowed) {
  if (windowed && cycle > newest_ + window_)
    return drop(stream + ": cycle " + std::to_string(cycle) + " is more than " + std::to_string(window_) + " cycles ahead of the newest (" +
                std::to_string(newest_) + ")");
  if (!owned(stream, writer)) return false;
  auto it = last_cycle_.find(stream);
  if (it != last_cycle_.end() && cycle < it->second)
    return drop(stream + ": cycle " + std::to_string(cycle) + " after " + std::to_string(it->second));
  last_cycle_[stream] = cycle;
  if (windowed) newest_ = std::max(newest_, cycle);
  return true;
}

namespace {
bool finite(const dds_sequence_double& s) {
  for (std::uint32_t i = 0; i < s._length; ++i)
    if (!std::isfinite(s._buffer[i])) return false;
  return true;
}
Eigen::VectorXd to_vector(const dds_sequence_double& s) {
  return Eigen::Map<const Eigen::VectorXd>(s._buffer, static_cast<Eigen::Index>(s._length));
}
}  // namespace

std::optional<StateSample> SampleChecker::state(const coop_AgentState& s, WriterId writer) {
  const auto dof = dof_.find(s.agent_id);
  if (dof == dof_.end()) return drop("AgentState: unknown agent id " + std::to_string(s.agent_id)), std::nullopt;
  if (s.q._length != static_cast<std::uint32_t>(dof->second) || s.q._buffer == nullptr)
    return drop("AgentState " + std::to_string(s.agent_id) + ": q has " + std::to_string(s.q._length) + " entries, expected " +
                std::to_string(dof->second)),
           std::nullopt;
  if ((s.qdot._length != 0 || dynamic_) && (s.qdot._length != s.q._length || s.qdot._buffer == nullptr))
    return drop("AgentState " + std::to_string(s.agent_id) + ": qdot has " + std::to_string(s.qdot._length) + " entries, expected " +
                (dynamic_ ? "" : "0 or ") + std::to_string(dof->second)),
           std::nullopt;
  if (!finite(s.q) || !finite(s.qdot) || !std::isfinite(s.stamp_s)) return drop("AgentState: non-finite values"), std::nullopt;
  if (!cycle_ok("AgentState " + std::to_string(s.agent_id), s.cycle, writer, true)) return std::nullopt;
  return StateSample{s.agent_id, s.cycle, s.stamp_s, to_vector(s.q), s.qdot._length ? to_vector(s.qdot) : Eigen::VectorXd()};
}

std::optional<CommandSample> SampleChecker::command(const coop_AgentCommand& s, WriterId writer) {
  const auto dof = dof_.find(s.agent_id);
  if (dof == dof_.end()) return drop("AgentCommand: unknown agent id " + std::to_string(s.agent_id)), std::nullopt;
  // the scenario's model says which input a controller commands: a kinematic robot takes no accelerations, a
  // dynamic one no rates
  const coop_CommandMode drive = dynamic_ ? coop_COMMAND_ACCELERATION : coop_COMMAND_VELOCITY;
  if (s.mode != drive && s.mode != coop_COMMAND_STOP)
    return drop("AgentCommand: mode " + std::to_string(static_cast<int>(s.mode)) + " is not " + (dynamic_ ? "acceleration" : "velocity") +
                " or stop (the scenario's model is " + (dynamic_ ? "dynamic" : "kinematic") + ")"),
           std::nullopt;
  const int expected = input_.at(s.agent_id);
  const bool carries_values = s.mode == drive || (dynamic_ && s.values._length != 0);  // a dynamic STOP may carry its braking
  if (carries_values && (s.values._length != static_cast<std::uint32_t>(expected) || s.values._buffer == nullptr))
    return drop("AgentCommand " + std::to_string(s.agent_id) + ": " + std::to_string(s.values._length) + " values, expected " +
                std::to_string(expected)),
           std::nullopt;
  if (!finite(s.values) || !std::isfinite(s.stamp_s) || !std::isfinite(s.expiry_s))
    return drop("AgentCommand: non-finite values"), std::nullopt;
  if (s.expiry_s < 0.0) return drop("AgentCommand " + std::to_string(s.agent_id) + ": negative expiry"), std::nullopt;
  if (!cycle_ok("AgentCommand " + std::to_string(s.agent_id), s.cycle, writer, true)) return std::nullopt;
  CommandSample c{s.agent_id, s.cycle, s.stamp_s, s.mode, Eigen::VectorXd::Zero(expected), carries_values, s.expiry_s, text(s.sender)};
  if (carries_values) c.values = to_vector(s.values);
  return c;
}

std::optional<PlanSample> SampleChecker::plan(const coop_ObjectPlan& s, WriterId writer) {
  if (s.agent_id != kCnmpcPlanId && !dof_.count(s.agent_id))
    return drop("ObjectPlan: unknown agent id " + std::to_string(s.agent_id)), std::nullopt;
  if (s.steps != static_cast<std::uint32_t>(horizon_))
    return drop("ObjectPlan: " + std::to_string(s.steps) + " steps, the horizon is " + std::to_string(horizon_)), std::nullopt;
  const std::uint32_t points = s.steps + 1;
  if (s.object_poses._length != points * 5 || s.base_poses._length != points * 3 || !s.object_poses._buffer ||
      !s.base_poses._buffer)
    return drop("ObjectPlan: trajectory lengths do not match " + std::to_string(s.steps) + " steps"), std::nullopt;
  const std::uint32_t velocities = dynamic_ ? points * 5 : 0;
  if (s.object_velocities._length != velocities || (velocities && !s.object_velocities._buffer))
    return drop("ObjectPlan: " + std::to_string(s.object_velocities._length) + " object velocity entries, expected " + std::to_string(velocities) +
                (dynamic_ ? " (the dynamic model hands the velocities down)" : " (the kinematic model has none)")),
           std::nullopt;
  if (!finite(s.object_poses) || !finite(s.base_poses) || !finite(s.object_velocities) || !std::isfinite(s.solve_time_ms))
    return drop("ObjectPlan: non-finite values"), std::nullopt;
  if (!cycle_ok("ObjectPlan " + std::to_string(s.agent_id), s.cycle, writer, true)) return std::nullopt;
  PlanSample p;
  p.agent_id = s.agent_id;
  p.cycle = s.cycle;
  p.rank = s.priority_rank;
  p.iterations = s.iterations;
  p.shifts = s.shifts;
  p.solve_time_ms = s.solve_time_ms;
  // the enums' names are the wire's (IDL edge): anything else is dropped
  const auto status = ocp::parse_solve_status(text(s.status));
  const auto source = policy::parse_plan_source(text(s.source));
  const auto solver = ocp::parse_solver_kind(text(s.solver));
  if (!status) return drop("ObjectPlan " + std::to_string(s.agent_id) + ": unknown status '" + text(s.status) + "'"), std::nullopt;
  if (!source) return drop("ObjectPlan " + std::to_string(s.agent_id) + ": unknown source '" + text(s.source) + "'"), std::nullopt;
  if (!solver) return drop("ObjectPlan " + std::to_string(s.agent_id) + ": unknown solver '" + text(s.solver) + "'"), std::nullopt;
  p.status = *status;
  p.source = *source;
  p.solver = *solver;
  for (std::uint32_t k = 0; k < points; ++k) {
    p.object_poses.push_back(Eigen::Map<const model::Pose5>(s.object_poses._buffer + 5 * k));
    p.base_poses.push_back(Eigen::Map<const Eigen::Vector3d>(s.base_poses._buffer + 3 * k));
    if (velocities) p.object_velocities.push_back(Eigen::Map<const model::Pose5>(s.object_velocities._buffer + 5 * k));
  }
  return p;
}

std::optional<PlantSampleView> SampleChecker::plant(const coop_PlantSample& s, WriterId writer) {
  if (!dynamic_) return drop("PlantSample: the scenario's model is kinematic"), std::nullopt;
  std::uint32_t joints = 0, inputs = 0;
  for (std::size_t i = 0; i < dofs_.size(); ++i) {
    joints += static_cast<std::uint32_t>(dofs_[i]);
    inputs += static_cast<std::uint32_t>(inputs_[i]);
  }
  auto sized = [](const dds_sequence_double& q, std::uint32_t n) { return q._length == n && (n == 0 || q._buffer != nullptr); };
  if (!sized(s.joint_velocities, joints) || !sized(s.torques, joints))
    return drop("PlantSample: " + std::to_string(s.joint_velocities._length) + " joint velocities and " + std::to_string(s.torques._length) +
                " torques, expected " + std::to_string(joints) + " each"),
           std::nullopt;
  if (!sized(s.applied, s.cycle == 0 ? 0 : inputs))
    return drop("PlantSample: " + std::to_string(s.applied._length) + " applied inputs at cycle " + std::to_string(s.cycle) + ", expected " +
                std::to_string(s.cycle == 0 ? 0 : inputs)),
           std::nullopt;
  PlantSampleView v;
  v.cycle = s.cycle;
  v.stamp_s = s.stamp_s;
  v.object_pose = Eigen::Map<const model::Pose5>(s.object_pose);
  v.object_velocity = Eigen::Map<const model::Pose5>(s.object_velocity);
  v.saturated_agents = s.saturated_agents;
  v.max_internal_force = s.max_internal_force;
  v.energy_j = s.energy_j;
  v.work_j = s.work_j;
  v.position_residual = s.position_residual;
  v.velocity_residual = s.velocity_residual;
  if (!finite(s.joint_velocities) || !finite(s.applied) || !finite(s.torques) || !v.object_pose.allFinite() || !v.object_velocity.allFinite() ||
      !std::isfinite(s.stamp_s) || !std::isfinite(v.max_internal_force) || !std::isfinite(v.energy_j) || !std::isfinite(v.work_j) ||
      !std::isfinite(v.position_residual) || !std::isfinite(v.velocity_residual))
    return drop("PlantSample: non-finite values"), std::nullopt;
  if (v.max_internal_force < 0 || v.position_residual < 0 || v.velocity_residual < 0 || s.saturated_agents > dofs_.size())
    return drop("PlantSample: a negative norm or more saturated agents than agents"), std::nullopt;
  if (!cycle_ok("PlantSample", s.cycle, writer, false)) return std::nullopt;
  std::uint32_t at = 0, at_input = 0;
  for (std::size_t i = 0; i < dofs_.size(); ++i) {
    v.joint_velocities.push_back(Eigen::Map<const Eigen::VectorXd>(s.joint_velocities._buffer + at, dofs_[i]));
    v.torques.push_back(Eigen::Map<const Eigen::VectorXd>(s.torques._buffer + at, dofs_[i]));
    if (s.applied._length) v.applied.push_back(Eigen::Map<const Eigen::VectorXd>(s.applied._buffer + at_input, inputs_[i]));
    at += static_cast<std::uint32_t>(dofs_[i]);
    at_input += static_cast<std::uint32_t>(inputs_[i]);
  }
  return v;
}

bool SampleChecker::known_participant(const std::string& name) const {
  if (name == kSimName || name == kRecorderName || name == kCnmpcName || name == kMocapName) return true;
  for (const auto& [id, n] : dof_)
    if (name == participant_name(static_cast<int>(id)) || name == actuator_name(static_cast<int>(id))) return true;
  return false;
}

std::optional<std::string> SampleChecker::stop(const coop_Stop& s, WriterId participant) {
  const std::string source = text(s.source), reason = text(s.reason);
  const bool from_operator = source.rfind(kOperatorSourcePrefix, 0) == 0 && source.size() > kOperatorSourcePrefix.size();
  if (!from_operator && !known_participant(source))
    return drop("Stop: from unknown participant '" + source + "' (an operator's is 'operator:<name>')"), std::nullopt;
  if (reason.empty()) return drop("Stop from " + source + ": no reason"), std::nullopt;
  const auto named = owner_.find("participant " + source);
  if (participant != kUnknownWriter && named != owner_.end() && named->second != participant) {
    ++foreign_;
    return drop("Stop from " + source + ": sent by another participant than " + source + "'s"), std::nullopt;
  }
  return reason;
}

bool SampleChecker::status(const coop_ParticipantStatus& s, WriterId participant) {
  const std::string name = text(s.name);
  if (!known_participant(name)) return drop("ParticipantStatus: unknown participant '" + name + "'");
  if (static_cast<int>(s.state) < 0 || s.state > coop_LIFECYCLE_FAILED || !std::isfinite(s.last_solve_ms))
    return drop("ParticipantStatus from " + name + ": invalid values");
  return owned("participant " + name, participant);
}

WriterId participant_of(dds_entity_t reader, dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, publication);
  if (!e) return kUnknownWriter;
  const WriterId p = e->participant_instance_handle;
  dds_builtintopic_free_endpoint(e);
  return p;
}

namespace {
dds_sequence_double view(const double* data, std::size_t n) {
  dds_sequence_double s{};
  s._maximum = static_cast<std::uint32_t>(n);
  s._length = static_cast<std::uint32_t>(n);
  s._buffer = const_cast<double*>(data);
  s._release = false;
  return s;
}
}  // namespace

double BodySample::yaw_rad() const { return std::atan2(rotation(1, 0), rotation(0, 0)); }

const BodySample* MocapSample::body(const std::string& name) const {
  for (const auto& b : bodies)
    if (b.name == name) return &b;
  return nullptr;
}

std::optional<MocapSample> SampleChecker::mocap(const coop_MocapFrame& s, WriterId writer) {
  if (!std::isfinite(s.stamp_s)) return drop("MocapFrame: non-finite stamp"), std::nullopt;
  if (s.frame_number < s.first_frame) return drop("MocapFrame: frame " + std::to_string(s.frame_number) + " before its first frame"), std::nullopt;
  if (s.frames_per_cycle == 0 || (s.frame_number - s.first_frame) / s.frames_per_cycle != s.cycle)
    return drop("MocapFrame: cycle " + std::to_string(s.cycle) + " is not its frame's (" + std::to_string(s.frame_number) + " from " +
                std::to_string(s.first_frame) + ", " + std::to_string(s.frames_per_cycle) + " per cycle)"), std::nullopt;
  if (s.bodies._length > coop_MAX_BODIES || (s.bodies._length > 0 && s.bodies._buffer == nullptr))
    return drop("MocapFrame: " + std::to_string(s.bodies._length) + " bodies"), std::nullopt;
  MocapSample m{s.cycle, s.frame_number, s.first_frame, s.frames_per_cycle, s.stamp_s, {}};
  for (std::uint32_t i = 0; i < s.bodies._length; ++i) {
    const coop_BodyPose& b = s.bodies._buffer[i];
    BodySample body;
    body.name = text(b.name);
    body.tracked = b.tracked;
    if (body.name.empty()) return drop("MocapFrame: a body without a name"), std::nullopt;
    if (m.body(body.name)) return drop("MocapFrame: body '" + body.name + "' twice"), std::nullopt;
    for (int k = 0; k < 3; ++k) body.position_m(k) = b.position[k];
    for (int k = 0; k < 9; ++k) body.rotation(k / 3, k % 3) = b.rotation[k];
    if (body.tracked) {
      if (!body.position_m.allFinite() || !body.rotation.allFinite() || body.position_m.norm() > 1000.0)
        return drop("MocapFrame: body '" + body.name + "': position or rotation not finite or beyond 1 km"), std::nullopt;
      if (!(body.rotation.transpose() * body.rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || body.rotation.determinant() < 0)
        return drop("MocapFrame: body '" + body.name + "': not a rotation matrix"), std::nullopt;
    }
    m.bodies.push_back(std::move(body));
  }
  if (!cycle_ok("MocapFrame", s.cycle, writer, false)) return std::nullopt;
  return m;
}

std::optional<ActuatorStatusSample> SampleChecker::actuator_status(const coop_ActuatorStatus& s) {
  if (!dof_.count(s.agent_id)) return drop("ActuatorStatus: unknown agent id " + std::to_string(s.agent_id)), std::nullopt;
  if (!std::isfinite(s.stamp_s) || !std::isfinite(s.frame_to_state_ms) || !std::isfinite(s.command_to_wire_ms) ||
      !finite(s.applied_rates))
    return drop("ActuatorStatus: non-finite values"), std::nullopt;
  if (s.applied_rates._length != 0 &&
      (s.applied_rates._buffer == nullptr || s.applied_rates._length != static_cast<std::uint32_t>(dof_.at(s.agent_id))))
    return drop("ActuatorStatus " + std::to_string(s.agent_id) + ": " + std::to_string(s.applied_rates._length) + " applied rates"),
           std::nullopt;
  ActuatorStatusSample a;
  a.agent_id = s.agent_id;
  a.state_cycle = s.state_cycle;
  a.command_cycle = s.command_cycle;
  a.applied = s.applied;
  a.rates_cycle = s.rates_cycle;
  if (s.applied_rates._length) a.applied_rates = to_vector(s.applied_rates);
  a.stamp_s = s.stamp_s;
  a.frame_to_state_ms = s.frame_to_state_ms;
  a.command_to_wire_ms = s.command_to_wire_ms;
  a.safety = text(s.safety);
  a.detail = text(s.detail);
  a.arm_transactions = s.arm_transactions;
  a.arm_timeouts = s.arm_timeouts;
  a.arm_failed_reads = s.arm_failed_reads;
  a.arm_bad_checksums = s.arm_bad_checksums;
  a.arm_resync_bytes = s.arm_resync_bytes;
  a.base_transactions = s.base_transactions;
  a.base_missed_replies = s.base_missed_replies;
  a.commands_taken = s.commands_taken;
  a.commands_rejected = s.commands_rejected;
  return a;
}

bool SampleChecker::mission(const coop_Mission& s, std::uint64_t scenario_file_hash) {
  const std::string name = text(s.scenario_name);
  if (s.scenario_hash != scenario_file_hash) return drop("Mission: " + name + " is another scenario file (its hash differs)");
  if (name != mission_name_ || s.agents != dof_.size() || s.steps != mission_steps_)
    return drop("Mission: " + name + " with " + std::to_string(s.agents) + " agents and " + std::to_string(s.steps) +
                " steps is not " + mission_name_ + "'s");
  return true;
}

bool SampleChecker::rearm(const coop_Rearm& s) {
  if (s.agent_id != kEveryRobot && !dof_.count(s.agent_id)) return drop("Rearm: unknown agent id " + std::to_string(s.agent_id));
  if (text(s.operator_name).empty()) return drop("Rearm: no operator named");
  return true;
}

void write_mocap(const Writer<coop_MocapFrame>& w, const MocapSample& m) {
  std::vector<coop_BodyPose> bodies(m.bodies.size());
  for (std::size_t i = 0; i < m.bodies.size(); ++i) {
    const auto& b = m.bodies[i];
    copy_string(bodies[i].name, b.name);
    bodies[i].tracked = b.tracked;
    for (int k = 0; k < 3; ++k) bodies[i].position[k] = b.tracked ? b.position_m(k) : 0.0;
    for (int k = 0; k < 9; ++k) bodies[i].rotation[k] = b.tracked ? b.rotation(k / 3, k % 3) : 0.0;
  }
  coop_MocapFrame f{};
  f.cycle = m.cycle;
  f.frame_number = m.frame_number;
  f.first_frame = m.first_frame;
  f.frames_per_cycle = m.frames_per_cycle;
  f.stamp_s = m.stamp_s;
  f.bodies._maximum = f.bodies._length = static_cast<std::uint32_t>(bodies.size());
  f.bodies._buffer = bodies.data();
  f.bodies._release = false;
  w.write(f);
}

void write_actuator_status(const Writer<coop_ActuatorStatus>& w, const ActuatorStatusSample& a) {
  coop_ActuatorStatus s{};
  s.agent_id = a.agent_id;
  s.state_cycle = a.state_cycle;
  s.command_cycle = a.command_cycle;
  s.applied = a.applied;
  s.rates_cycle = a.rates_cycle;
  s.applied_rates = view(a.applied_rates.data(), static_cast<std::size_t>(a.applied_rates.size()));
  s.stamp_s = a.stamp_s;
  copy_string(s.safety, a.safety);
  s.frame_to_state_ms = a.frame_to_state_ms;
  s.command_to_wire_ms = a.command_to_wire_ms;
  s.arm_transactions = a.arm_transactions;
  s.arm_timeouts = a.arm_timeouts;
  s.arm_failed_reads = a.arm_failed_reads;
  s.arm_bad_checksums = a.arm_bad_checksums;
  s.arm_resync_bytes = a.arm_resync_bytes;
  s.base_transactions = a.base_transactions;
  s.base_missed_replies = a.base_missed_replies;
  s.commands_taken = a.commands_taken;
  s.commands_rejected = a.commands_rejected;
  copy_string(s.detail, a.detail);
  w.write(s);
}

void write_state(const Writer<coop_AgentState>& w, std::uint32_t agent_id, std::uint32_t cycle, const Eigen::VectorXd& q,
                 const Eigen::VectorXd& qdot, std::uint32_t flags) {
  coop_AgentState s{};
  s.flags = flags;
  s.agent_id = agent_id;
  s.cycle = cycle;
  s.stamp_s = monotonic_s();
  s.q = view(q.data(), static_cast<std::size_t>(q.size()));
  s.qdot = view(qdot.data(), static_cast<std::size_t>(qdot.size()));
  w.write(s);
}

void write_command(const Writer<coop_AgentCommand>& w, std::uint32_t agent_id, std::uint32_t cycle,
                   const Eigen::VectorXd& values, const std::string& sender, double expiry_s, coop_CommandMode mode) {
  coop_AgentCommand c{};
  c.agent_id = agent_id;
  c.cycle = cycle;
  c.stamp_s = monotonic_s();
  c.mode = mode;
  c.values = view(values.data(), static_cast<std::size_t>(values.size()));
  c.expiry_s = expiry_s;
  copy_string(c.sender, sender);
  w.write(c);
}

void write_plan(const Writer<coop_ObjectPlan>& w, std::uint32_t agent_id, std::uint32_t cycle, std::uint32_t rank,
                double sampling_time_s, const policy::ObjectPlan& plan, const policy::SolveReport& report, int shifts) {
  std::vector<double> poses, velocities, bases;
  for (const auto& p : plan.object_poses) poses.insert(poses.end(), p.data(), p.data() + 5);
  for (const auto& v : plan.object_velocities) velocities.insert(velocities.end(), v.data(), v.data() + 5);
  for (const auto& b : plan.base_poses) bases.insert(bases.end(), b.data(), b.data() + 3);
  coop_ObjectPlan s{};
  s.agent_id = agent_id;
  s.cycle = cycle;
  s.priority_rank = rank;
  s.sampling_time_s = sampling_time_s;
  s.steps = static_cast<std::uint32_t>(plan.object_poses.size()) - 1;
  s.object_poses = view(poses.data(), poses.size());
  s.object_velocities = view(velocities.data(), velocities.size());
  s.base_poses = view(bases.data(), bases.size());
  copy_string(s.status, ocp::to_string(report.result.status));
  copy_string(s.source, policy::to_string(report.source));
  copy_string(s.solver, ocp::to_string(report.result.solver));
  s.iterations = static_cast<std::uint32_t>(report.result.iterations);
  s.solve_time_ms = report.result.solve_time_s * 1e3;
  s.shifts = static_cast<std::uint32_t>(shifts);
  w.write(s);
}

void write_plant_sample(const Writer<coop_PlantSample>& w, const PlantSampleView& v) {
  std::vector<double> joint_velocities, applied, torques;
  auto append = [](std::vector<double>& to, const std::vector<Eigen::VectorXd>& from) {
    for (const auto& x : from) to.insert(to.end(), x.data(), x.data() + x.size());
  };
  append(joint_velocities, v.joint_velocities);
  append(applied, v.applied);
  append(torques, v.torques);
  coop_PlantSample s{};
  s.cycle = v.cycle;
  s.stamp_s = monotonic_s();
  for (int k = 0; k < 5; ++k) {
    s.object_pose[k] = v.object_pose(k);
    s.object_velocity[k] = v.object_velocity(k);
  }
  s.joint_velocities = view(joint_velocities.data(), joint_velocities.size());
  s.applied = view(applied.data(), applied.size());
  s.torques = view(torques.data(), torques.size());
  s.saturated_agents = v.saturated_agents;
  s.max_internal_force = v.max_internal_force;
  s.energy_j = v.energy_j;
  s.work_j = v.work_j;
  s.position_residual = v.position_residual;
  s.velocity_residual = v.velocity_residual;
  w.write(s);
}

void write_stop(const Writer<coop_Stop>& w, const std::string& source, std::uint32_t cycle, const std::string& reason) {
  coop_Stop s{};
  copy_string(s.source, source);
  s.cycle = cycle;
  copy_string(s.reason, reason);
  w.write(s);
}

void write_status(const Writer<coop_ParticipantStatus>& w, const std::string& name, coop_Lifecycle state,
                  std::uint32_t cycle, double last_solve_ms, std::uint32_t fallbacks, std::uint32_t dropped,
                  const std::string& detail, std::uint32_t deadline_misses) {
  coop_ParticipantStatus s{};
  copy_string(s.name, name);
  s.state = state;
  s.last_cycle = cycle;
  s.last_solve_ms = last_solve_ms;
  s.fallbacks = fallbacks;
  s.dropped_samples = dropped;
  s.deadline_misses = deadline_misses;
  copy_string(s.detail, detail);
  w.write(s);
}

std::uint64_t scenario_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint64_t h = 1469598103934665603ull;
  for (auto it = std::istreambuf_iterator<char>(in); it != std::istreambuf_iterator<char>(); ++it) {
    h ^= static_cast<unsigned char>(*it);
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace coop::dds
