// SampleChecker, rule by rule: one row per rule, each a sample that breaks it (dropped, counted, the reason
// named) or a sample at its edge that must pass. The scenario is the thesis' 5.2.2: agents 1 and 2 with six
// joints each, horizon 3; the dynamic model's rows use 5.1.2 (DNMPC) and 5.1.1 (CNMPC) with the same agents
// and the horizon set to 3. No DDS traffic: the samples are built in memory.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "coop/dds/messages.hpp"

using namespace coop;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// a sequence viewing `v` (which the row keeps alive)
dds_sequence_double seq(std::vector<double>& v) {
  dds_sequence_double s{};
  s._maximum = s._length = static_cast<std::uint32_t>(v.size());
  s._buffer = v.empty() ? nullptr : v.data();
  return s;
}

template <std::size_t N>
void set(char (&field)[N], const std::string& text) {
  std::snprintf(field, N, "%s", text.c_str());
}

const scenario::Scenario& thesis() {
  static const scenario::Scenario sc = scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  return sc;
}

scenario::Scenario with_horizon_3(const std::string& file) {
  scenario::Scenario sc = scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/" + file);
  sc.horizon = 3;
  return sc;
}
const scenario::Scenario& dynamic_dnmpc() {
  static const scenario::Scenario sc = with_horizon_3("thesis-5.1.2-dynamic-dnmpc.yaml");
  return sc;
}
const scenario::Scenario& dynamic_cnmpc() {
  static const scenario::Scenario sc = with_horizon_3("thesis-5.1.1-dynamic-cnmpc.yaml");
  return sc;
}

// each returns whether the checker accepted its last sample; the samples before it set up the rule (a cycle)
using Feed = std::function<bool(dds::SampleChecker&)>;

Feed state(std::function<void(coop_AgentState&, std::vector<double>& q, std::vector<double>& qdot)> edit,
           std::uint32_t previous_cycle = 0, bool with_previous = false) {
  return [=](dds::SampleChecker& c) {
    std::vector<double> q(6, 0.1), qdot;
    coop_AgentState s{};
    s.agent_id = 1;
    s.cycle = 3;
    s.stamp_s = 1.0;
    if (with_previous) {
      coop_AgentState p = s;
      p.cycle = previous_cycle;
      p.q = seq(q);
      c.state(p);
    }
    edit(s, q, qdot);
    s.q = seq(q);
    s.qdot = seq(qdot);
    return c.state(s).has_value();
  };
}

Feed command(std::function<void(coop_AgentCommand&, std::vector<double>& values)> edit, bool after_cycle_5 = false) {
  return [=](dds::SampleChecker& c) {
    std::vector<double> values(6, 0.05);
    coop_AgentCommand s{};
    s.agent_id = 2;
    s.cycle = 4;
    s.mode = coop_COMMAND_VELOCITY;
    s.expiry_s = 0.15;
    set(s.sender, "agent-2");
    if (after_cycle_5) {
      coop_AgentCommand p = s;
      p.cycle = 5;
      p.values = seq(values);
      c.command(p);
    }
    edit(s, values);
    s.values = seq(values);
    return c.command(s).has_value();
  };
}

Feed plan(std::function<void(coop_ObjectPlan&, std::vector<double>& poses, std::vector<double>& bases)> edit,
          bool after_cycle_5 = false) {
  return [=](dds::SampleChecker& c) {
    std::vector<double> poses(5 * 4, 0.2), bases(3 * 4, 0.0);
    coop_ObjectPlan s{};
    s.agent_id = 1;
    s.cycle = 4;
    s.priority_rank = 1;
    s.sampling_time_s = 0.1;
    s.steps = 3;
    set(s.status, "solved");
    set(s.source, "solved");
    set(s.solver, "rti");
    if (after_cycle_5) {
      coop_ObjectPlan p = s;
      p.cycle = 5;
      p.object_poses = seq(poses);
      p.base_poses = seq(bases);
      c.plan(p);
    }
    edit(s, poses, bases);
    s.object_poses = seq(poses);
    s.base_poses = seq(bases);
    return c.plan(s).has_value();
  };
}

// A dynamic plan: plan()'s with 5 (N + 1) object velocities, edited.
Feed plan_with_velocities(std::function<void(std::vector<double>& velocities)> edit) {
  return [=](dds::SampleChecker& c) {
    std::vector<double> velocities(5 * 4, 0.01);
    edit(velocities);
    return plan([&](auto& s, auto&, auto&) { s.object_velocities = seq(velocities); })(c);
  };
}

// The dynamic plant's sample of cycle 3 for two 6-joint agents, each commanded `input` values.
Feed plant(int input, std::function<void(coop_PlantSample&, std::vector<double>& qd, std::vector<double>& applied, std::vector<double>& tau)> edit,
           bool after_cycle_5 = false) {
  return [=](dds::SampleChecker& c) {
    std::vector<double> qd(12, 0.1), applied(2 * input, 0.5), tau(12, 2.0);
    coop_PlantSample s{};
    s.cycle = 3;
    s.stamp_s = 1.0;
    s.energy_j = 20.0;
    s.max_internal_force = 0.1;
    if (after_cycle_5) {
      coop_PlantSample p = s;
      p.cycle = 5;
      p.joint_velocities = seq(qd);
      p.applied = seq(applied);
      p.torques = seq(tau);
      c.plant(p);
    }
    edit(s, qd, applied, tau);
    s.joint_velocities = seq(qd);
    s.applied = seq(applied);
    s.torques = seq(tau);
    return c.plant(s).has_value();
  };
}

Feed stop(const std::string& source, const std::string& reason) {
  return [=](dds::SampleChecker& c) {
    coop_Stop s{};
    set(s.source, source);
    set(s.reason, reason);
    return c.stop(s).has_value();
  };
}

Feed status(const std::string& name, int state, double solve_ms = 1.0) {
  return [=](dds::SampleChecker& c) {
    coop_ParticipantStatus s{};
    set(s.name, name);
    s.state = static_cast<coop_Lifecycle>(state);
    s.last_solve_ms = solve_ms;
    return c.status(s);
  };
}

// A motion-capture frame of cycle 3 (frames 100 + 3 x 10 from 100, 10 per cycle) with one tracked body.
Feed mocap(std::function<void(coop_MocapFrame&, std::vector<coop_BodyPose>&)> edit, bool after_cycle_5 = false) {
  return [=](dds::SampleChecker& c) {
    std::vector<coop_BodyPose> bodies(1);
    set(bodies[0].name, "base-1");
    bodies[0].tracked = true;
    bodies[0].position[0] = 0.5;
    const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    std::copy(identity, identity + 9, bodies[0].rotation);
    coop_MocapFrame f{};
    f.cycle = 3;
    f.first_frame = 100;
    f.frames_per_cycle = 10;
    f.frame_number = 130;
    f.stamp_s = 1.0;
    if (after_cycle_5) {
      coop_MocapFrame p = f;
      p.cycle = 5;
      p.frame_number = 150;
      p.bodies._length = p.bodies._maximum = 0;
      c.mocap(p);
    }
    edit(f, bodies);
    f.bodies._buffer = bodies.data();
    f.bodies._length = f.bodies._maximum = static_cast<std::uint32_t>(bodies.size());
    return c.mocap(f).has_value();
  };
}

Feed actuator_status(std::function<void(coop_ActuatorStatus&, std::vector<double>& rates)> edit) {
  return [=](dds::SampleChecker& c) {
    std::vector<double> rates(6, 0.0);
    coop_ActuatorStatus a{};
    a.agent_id = 2;
    a.stamp_s = 1.0;
    set(a.safety, "driving");
    edit(a, rates);
    a.applied_rates = seq(rates);
    return c.actuator_status(a).has_value();
  };
}

Feed rearm(std::uint32_t agent_id, const std::string& who) {
  return [=](dds::SampleChecker& c) {
    coop_Rearm r{};
    r.agent_id = agent_id;
    set(r.operator_name, who);
    return c.rearm(r);
  };
}

/// The Mission of thesis() (its file's hash 42 here), with `edit` applied.
Feed mission(std::function<void(coop_Mission&)> edit) {
  return [=](dds::SampleChecker& c) {
    coop_Mission m{};
    set(m.scenario_name, thesis().name);
    m.scenario_hash = 42;
    m.agents = static_cast<std::uint32_t>(thesis().agents.size());
    m.steps = static_cast<std::uint32_t>(thesis().steps());
    edit(m);
    return c.mission(m, 42);
  };
}

struct Rule {
  std::string name;
  Feed feed;
  bool accepted;
  std::string reason;  ///< in last_reason() when dropped
  const scenario::Scenario& (*scenario)() = thesis;
};

std::ostream& operator<<(std::ostream& o, const Rule& r) { return o << r.name; }

const std::vector<Rule>& rules() {
  static const std::vector<Rule> r = {
      // AgentState
      {"StateValid", state([](auto&, auto&, auto&) {}), true, ""},
      {"StateWithQdotOfTheSameLength", state([](auto&, auto&, auto& qdot) { qdot.assign(6, 0.0); }), true, ""},
      {"StateUnknownAgent", state([](auto& s, auto&, auto&) { s.agent_id = 7; }), false, "unknown agent id 7"},
      {"StateQTooShort", state([](auto&, auto& q, auto&) { q.resize(5); }), false, "q has 5 entries, expected 6"},
      {"StateQTooLong", state([](auto&, auto& q, auto&) { q.resize(7, 0.0); }), false, "q has 7 entries, expected 6"},
      {"StateQdotOfAnotherLength", state([](auto&, auto&, auto& qdot) { qdot.assign(3, 0.0); }), false, "qdot has 3 entries"},
      {"StateNaNInQ", state([](auto&, auto& q, auto&) { q[2] = kNaN; }), false, "non-finite"},
      {"StateInfInQdot", state([](auto&, auto&, auto& qdot) { qdot.assign(6, 0.0), qdot[0] = kInf; }), false, "non-finite"},
      {"StateInfStamp", state([](auto& s, auto&, auto&) { s.stamp_s = kInf; }), false, "non-finite"},
      {"StateCycleGoingBackwards", state([](auto&, auto&, auto&) {}, 4, true), false, "cycle 3 after 4"},
      {"StateSameCycleAgain", state([](auto&, auto&, auto&) {}, 3, true), true, ""},
      // AgentCommand
      {"CommandValid", command([](auto&, auto&) {}), true, ""},
      {"CommandStopWithoutValues", command([](auto& s, auto& v) { s.mode = coop_COMMAND_STOP, v.clear(); }), true, ""},
      {"CommandUnknownAgent", command([](auto& s, auto&) { s.agent_id = 9; }), false, "unknown agent id 9"},
      {"CommandTorqueMode", command([](auto& s, auto&) { s.mode = coop_COMMAND_TORQUE; }), false, "is not velocity or stop"},
      {"CommandAccelerationToAKinematicRobot", command([](auto& s, auto&) { s.mode = coop_COMMAND_ACCELERATION; }), false,
       "mode 3 is not velocity or stop (the scenario's model is kinematic)"},
      {"CommandWrongLength", command([](auto&, auto& v) { v.resize(4); }), false, "4 values, expected 6"},
      {"CommandNaNValue", command([](auto&, auto& v) { v[5] = kNaN; }), false, "non-finite"},
      {"CommandInfExpiry", command([](auto& s, auto&) { s.expiry_s = kInf; }), false, "non-finite"},
      {"CommandNegativeExpiry", command([](auto& s, auto&) { s.expiry_s = -0.1; }), false, "negative expiry"},
      {"CommandZeroExpiry", command([](auto& s, auto&) { s.expiry_s = 0.0; }), true, ""},
      {"CommandCycleGoingBackwards", command([](auto&, auto&) {}, true), false, "cycle 4 after 5"},
      // ObjectPlan
      {"PlanValid", plan([](auto&, auto&, auto&) {}), true, ""},
      {"PlanOfTheCentralizedController", plan([](auto& s, auto&, auto&) { s.agent_id = dds::kCnmpcPlanId; }), true, ""},
      {"PlanUnknownAgent", plan([](auto& s, auto&, auto&) { s.agent_id = 3; }), false, "unknown agent id 3"},
      {"PlanStepsOtherThanTheHorizon", plan([](auto& s, auto&, auto&) { s.steps = 4; }), false, "4 steps, the horizon is 3"},
      {"PlanPosesShort", plan([](auto&, auto& p, auto&) { p.resize(19); }), false, "trajectory lengths"},
      {"PlanBasesLong", plan([](auto&, auto&, auto& b) { b.resize(15, 0.0); }), false, "trajectory lengths"},
      {"PlanNaNPose", plan([](auto&, auto& p, auto&) { p[7] = kNaN; }), false, "non-finite"},
      {"PlanInfSolveTime", plan([](auto& s, auto&, auto&) { s.solve_time_ms = kInf; }), false, "non-finite"},
      {"PlanUnknownSolver", plan([](auto& s, auto&, auto&) { set(s.solver, "acados"); }), false, "unknown solver 'acados'"},
      {"PlanUnknownStatus", plan([](auto& s, auto&, auto&) { set(s.status, "fine"); }), false, "unknown status 'fine'"},
      {"PlanUnknownSource", plan([](auto& s, auto&, auto&) { set(s.source, "guessed"); }), false, "unknown source 'guessed'"},
      {"PlanEveryStatusName", [](dds::SampleChecker& c) {
         bool all = true;  // each status the solvers report passes (the wire carries to_string's names)
         for (auto st : {ocp::SolveStatus::solved, ocp::SolveStatus::acceptable, ocp::SolveStatus::iteration_limit,
                         ocp::SolveStatus::time_limit, ocp::SolveStatus::infeasible, ocp::SolveStatus::failed})
           all = all && plan([st](auto& s, auto&, auto&) { set(s.status, ocp::to_string(st)); })(c);
         return all;
       }, true, ""},
      {"PlanCycleGoingBackwards", plan([](auto&, auto&, auto&) {}, true), false, "cycle 4 after 5"},
      // the dynamic model: states carry q', commands the NMPC's input, plans the object's velocities
      {"DynamicStateWithVelocities", state([](auto&, auto&, auto& qdot) { qdot.assign(6, 0.0); }), true, "", dynamic_dnmpc},
      {"DynamicStateWithoutVelocities", state([](auto&, auto&, auto&) {}), false, "qdot has 0 entries, expected 6", dynamic_dnmpc},
      {"DynamicCommandJointAccelerations", command([](auto& s, auto&) { s.mode = coop_COMMAND_ACCELERATION; }), true, "", dynamic_dnmpc},
      {"DynamicCommandOfRates", command([](auto&, auto&) {}), false, "is not acceleration or stop (the scenario's model is dynamic)",
       dynamic_dnmpc},
      {"DynamicStopWithItsBrakingInput", command([](auto& s, auto&) { s.mode = coop_COMMAND_STOP; }), true, "", dynamic_dnmpc},
      {"DynamicStopWithoutValues", command([](auto& s, auto& v) { s.mode = coop_COMMAND_STOP, v.clear(); }), true, "", dynamic_dnmpc},
      {"DynamicStopOfAnotherLength", command([](auto& s, auto& v) { s.mode = coop_COMMAND_STOP, v.resize(4); }), false,
       "4 values, expected 6", dynamic_dnmpc},
      {"DynamicCnmpcObjectAcceleration", command([](auto& s, auto& v) { s.mode = coop_COMMAND_ACCELERATION, v.resize(5); }), true, "",
       dynamic_cnmpc},
      {"DynamicCnmpcCommandOfJointLength", command([](auto& s, auto&) { s.mode = coop_COMMAND_ACCELERATION; }), false,
       "6 values, expected 5", dynamic_cnmpc},
      {"DynamicPlanWithVelocities", plan_with_velocities([](auto&) {}), true, "", dynamic_dnmpc},
      {"DynamicPlanWithoutVelocities", plan([](auto&, auto&, auto&) {}), false, "0 object velocity entries, expected 20", dynamic_dnmpc},
      {"DynamicPlanVelocitiesShort", plan_with_velocities([](auto& v) { v.resize(15); }), false, "15 object velocity entries", dynamic_dnmpc},
      {"DynamicPlanNaNVelocity", plan_with_velocities([](auto& v) { v[3] = kNaN; }), false, "non-finite", dynamic_dnmpc},
      {"KinematicPlanWithVelocities", plan_with_velocities([](auto&) {}), false, "the kinematic model has none"},
      // PlantSample (the dynamic plant's record)
      {"PlantValid", plant(6, [](auto&, auto&, auto&, auto&) {}), true, "", dynamic_dnmpc},
      {"PlantCnmpcAppliesTheObjectsAcceleration", plant(5, [](auto&, auto&, auto&, auto&) {}), true, "", dynamic_cnmpc},
      {"PlantCnmpcWithJointLengthInputs", plant(6, [](auto&, auto&, auto&, auto&) {}), false, "12 applied inputs at cycle 3, expected 10",
       dynamic_cnmpc},
      {"PlantCycleZeroAppliedNothing", plant(6, [](auto& s, auto&, auto& u, auto&) { s.cycle = 0, u.clear(); }), true, "", dynamic_dnmpc},
      {"PlantCycleZeroWithInputs", plant(6, [](auto& s, auto&, auto&, auto&) { s.cycle = 0; }), false, "12 applied inputs at cycle 0, expected 0",
       dynamic_dnmpc},
      {"PlantWithoutInputsLater", plant(6, [](auto&, auto&, auto& u, auto&) { u.clear(); }), false, "0 applied inputs at cycle 3, expected 12",
       dynamic_dnmpc},
      {"PlantTorquesShort", plant(6, [](auto&, auto&, auto&, auto& t) { t.resize(11); }), false, "11 torques, expected 12 each", dynamic_dnmpc},
      {"PlantVelocitiesLong", plant(6, [](auto&, auto& qd, auto&, auto&) { qd.resize(13, 0.0); }), false, "13 joint velocities", dynamic_dnmpc},
      {"PlantNaNEnergy", plant(6, [](auto& s, auto&, auto&, auto&) { s.energy_j = kNaN; }), false, "non-finite", dynamic_dnmpc},
      {"PlantInfTorque", plant(6, [](auto&, auto&, auto&, auto& t) { t[4] = kInf; }), false, "non-finite", dynamic_dnmpc},
      {"PlantNegativeResidual", plant(6, [](auto& s, auto&, auto&, auto&) { s.velocity_residual = -1e-3; }), false, "negative norm",
       dynamic_dnmpc},
      {"PlantMoreSaturatedThanAgents", plant(6, [](auto& s, auto&, auto&, auto&) { s.saturated_agents = 3; }), false,
       "more saturated agents than agents", dynamic_dnmpc},
      {"PlantCycleGoingBackwards", plant(6, [](auto&, auto&, auto&, auto&) {}, true), false, "cycle 3 after 5", dynamic_dnmpc},
      {"PlantOfAKinematicRun", plant(6, [](auto&, auto&, auto&, auto&) {}), false, "the scenario's model is kinematic"},
      // Stop
      {"StopFromTheSim", stop("sim", "finished"), true, ""},
      {"StopFromTheRecorder", stop("coop", "interrupted"), true, ""},
      {"StopFromAnAgent", stop("agent-2", "lost participant agent-1"), true, ""},
      {"StopFromTheCentralizedController", stop("cnmpc", "x"), true, ""},
      {"StopFromAnAgentNotInTheRun", stop("agent-3", "forged"), false, "unknown participant 'agent-3'"},
      {"StopFromAStranger", stop("mallory", "forged"), false, "unknown participant 'mallory'"},
      {"StopWithoutReason", stop("sim", ""), false, "no reason"},
      {"StopFromAnOperator", stop("operator:lab-operator", "e-stop"), true, ""},
      {"StopFromAnOperatorWithoutAName", stop("operator:", "e-stop"), false, "unknown participant 'operator:'"},
      // Mission
      {"MissionOfThisScenario", mission([](auto&) {}), true, ""},
      {"MissionOfAnotherFile", mission([](auto& m) { m.scenario_hash = 43; }), false, "is another scenario file"},
      {"MissionWithOtherSteps", mission([](auto& m) { m.steps += 1; }), false, "201 steps is not"},
      {"MissionWithOtherAgents", mission([](auto& m) { m.agents = 3; }), false, "with 3 agents"},
      // ParticipantStatus
      {"StatusValid", status("agent-1", coop_LIFECYCLE_RUNNING), true, ""},
      {"StatusLastLifecycleState", status("sim", coop_LIFECYCLE_FAILED), true, ""},
      {"StatusUnknownParticipant", status("agent-5", coop_LIFECYCLE_READY), false, "unknown participant 'agent-5'"},
      {"StatusStateOutOfRange", status("sim", coop_LIFECYCLE_FAILED + 1), false, "invalid values"},
      {"StatusNaNSolveTime", status("cnmpc", coop_LIFECYCLE_RUNNING, kNaN), false, "invalid values"},
      {"StatusOfAnActuatorAndTheMocap", [](dds::SampleChecker& c) {
         return status("actuator-2", coop_LIFECYCLE_READY)(c) && status("mocap", coop_LIFECYCLE_RUNNING)(c);
       }, true, ""},
      {"StatusOfAnActuatorNotInTheRun", status("actuator-3", coop_LIFECYCLE_READY), false, "unknown participant 'actuator-3'"},
      // MocapFrame
      {"MocapValid", mocap([](auto&, auto&) {}), true, ""},
      {"MocapUntrackedBodyWithNaNs", mocap([](auto&, auto& b) { b[0].tracked = false, b[0].position[0] = kNaN; }), true, ""},
      {"MocapNoBodies", mocap([](auto&, auto& b) { b.clear(); }), true, ""},
      {"MocapCycleNotItsFrames", mocap([](auto& f, auto&) { f.cycle = 4; }), false, "cycle 4 is not its frame's"},
      {"MocapZeroFramesPerCycle", mocap([](auto& f, auto&) { f.frames_per_cycle = 0; }), false, "is not its frame's"},
      {"MocapFrameBeforeItsFirst", mocap([](auto& f, auto&) { f.frame_number = 99; }), false, "frame 99 before its first frame"},
      {"MocapBodyTwice", mocap([](auto&, auto& b) { b.push_back(b[0]); }), false, "body 'base-1' twice"},
      {"MocapBodyWithoutName", mocap([](auto&, auto& b) { set(b[0].name, ""); }), false, "a body without a name"},
      {"MocapNaNPosition", mocap([](auto&, auto& b) { b[0].position[1] = kNaN; }), false, "not finite or beyond 1 km"},
      {"MocapPositionBeyondAKilometre", mocap([](auto&, auto& b) { b[0].position[2] = 1500.0; }), false, "beyond 1 km"},
      {"MocapNotARotation", mocap([](auto&, auto& b) { b[0].rotation[0] = 2.0; }), false, "not a rotation matrix"},
      {"MocapAReflection", mocap([](auto&, auto& b) { b[0].rotation[8] = -1.0; }), false, "not a rotation matrix"},
      {"MocapInfStamp", mocap([](auto& f, auto&) { f.stamp_s = kInf; }), false, "non-finite stamp"},
      {"MocapCycleGoingBackwards", mocap([](auto&, auto&) {}, true), false, "cycle 3 after 5"},
      // ActuatorStatus
      {"ActuatorStatusValid", actuator_status([](auto&, auto&) {}), true, ""},
      {"ActuatorStatusWithoutRatesYet", actuator_status([](auto&, auto& r) { r.clear(); }), true, ""},
      {"ActuatorStatusUnknownAgent", actuator_status([](auto& a, auto&) { a.agent_id = 4; }), false, "unknown agent id 4"},
      {"ActuatorStatusRatesOfAnotherLength", actuator_status([](auto&, auto& r) { r.resize(5); }), false, "5 applied rates"},
      {"ActuatorStatusNaNRate", actuator_status([](auto&, auto& r) { r[3] = kNaN; }), false, "non-finite"},
      {"ActuatorStatusInfLatency", actuator_status([](auto& a, auto&) { a.command_to_wire_ms = kInf; }), false, "non-finite"},
      // Rearm
      {"RearmOneRobot", rearm(1, "operator"), true, ""},
      {"RearmEveryRobot", rearm(dds::kEveryRobot, "operator"), true, ""},
      {"RearmUnknownRobot", rearm(3, "operator"), false, "unknown agent id 3"},
      {"RearmWithoutAnOperator", rearm(1, ""), false, "no operator named"},
  };
  return r;
}

class SampleCheckerRule : public ::testing::TestWithParam<Rule> {};

}  // namespace

TEST_P(SampleCheckerRule, AcceptsOrDropsCountsAndNamesTheReason) {
  const Rule& rule = GetParam();
  dds::SampleChecker checker(rule.scenario());
  const bool accepted = rule.feed(checker);
  EXPECT_EQ(accepted, rule.accepted) << checker.last_reason();
  if (rule.accepted) {
    EXPECT_EQ(checker.dropped(), 0) << checker.last_reason();
  } else {
    EXPECT_EQ(checker.dropped(), 1);
    EXPECT_NE(checker.last_reason().find(rule.reason), std::string::npos)
        << "reason '" << checker.last_reason() << "' does not say '" << rule.reason << "'";
  }
}

INSTANTIATE_TEST_SUITE_P(EveryRule, SampleCheckerRule, ::testing::ValuesIn(rules()),
                         [](const ::testing::TestParamInfo<Rule>& info) { return info.param.name; });

// Well-formed forgeries (tests/dds/test_dds_runs.cpp has them over DDS): the stream's first writer owns it,
// and no cycle is far ahead of the newest.
namespace {
std::optional<dds::CommandSample> command_of(dds::SampleChecker& c, std::uint32_t agent, std::uint32_t cycle, dds::WriterId writer) {
  std::vector<double> values(6, 0.05);
  coop_AgentCommand s{};
  s.agent_id = agent;
  s.cycle = cycle;
  s.mode = coop_COMMAND_VELOCITY;
  s.expiry_s = 0.15;
  set(s.sender, "agent-" + std::to_string(agent));
  s.values = seq(values);
  return c.command(s, writer);
}
bool stop_of(dds::SampleChecker& c, const std::string& source, dds::WriterId participant) {
  coop_Stop s{};
  set(s.source, source);
  set(s.reason, "finished");
  return c.stop(s, participant).has_value();
}
bool status_of(dds::SampleChecker& c, const std::string& name, dds::WriterId participant) {
  coop_ParticipantStatus s{};
  set(s.name, name);
  s.state = coop_LIFECYCLE_READY;
  return c.status(s, participant);
}
}  // namespace

TEST(SampleCheckerStreams, AStreamBelongsToTheWriterThatFirstPublishedIt) {
  dds::SampleChecker c(thesis());
  EXPECT_TRUE(command_of(c, 1, 0, 7));
  EXPECT_FALSE(command_of(c, 1, 1, 8)) << "a second writer of robot 1's commands";
  EXPECT_NE(c.last_reason().find("AgentCommand 1: from a second writer"), std::string::npos) << c.last_reason();
  EXPECT_TRUE(command_of(c, 1, 1, 7));
  EXPECT_TRUE(command_of(c, 2, 1, 8)) << "robot 2's commands are another stream";
  EXPECT_TRUE(command_of(c, 2, 2, dds::kUnknownWriter)) << "a caller that does not say the writer binds nothing";
  // a name belongs to the participant whose status first said it; a Stop in that name from another is dropped
  EXPECT_TRUE(status_of(c, "sim", 5));
  EXPECT_FALSE(status_of(c, "sim", 6)) << "a status in the sim's name from another participant";
  EXPECT_TRUE(stop_of(c, "sim", 5));
  EXPECT_FALSE(stop_of(c, "sim", 6)) << "a Stop in the sim's name from another participant";
  EXPECT_NE(c.last_reason().find("Stop from sim: sent by another participant than sim's"), std::string::npos) << c.last_reason();
  EXPECT_TRUE(stop_of(c, "agent-1", 6)) << "a Stop from a participant not yet seen is taken: it only stops the team";
  EXPECT_EQ(c.dropped(), 3);
  EXPECT_EQ(c.foreign_writer_drops(), 3);
}

TEST(SampleCheckerStreams, NoCycleIsFarAheadOfTheNewestAccepted) {
  dds::SampleChecker c(thesis());  // horizon 3: the window is its minimum, 20 cycles
  ASSERT_EQ(c.cycle_window(), 20u);
  EXPECT_FALSE(command_of(c, 1, 21, 7)) << "a first sample 21 cycles into a mission that is at 0";
  EXPECT_NE(c.last_reason().find("AgentCommand 1: cycle 21 is more than 20 cycles ahead of the newest (0)"), std::string::npos)
      << c.last_reason();
  EXPECT_TRUE(command_of(c, 1, 20, 7));
  EXPECT_TRUE(command_of(c, 2, 40, 8)) << "the window moves with the newest accepted cycle";
  EXPECT_FALSE(command_of(c, 2, 1000000, 8)) << "far ahead, even from the stream's writer";
  EXPECT_TRUE(command_of(c, 2, 41, 8)) << "a far-future sample did not move the stream on";
  EXPECT_EQ(c.dropped(), 2);
  EXPECT_EQ(c.foreign_writer_drops(), 0);
}
