#pragma once
// The controllers of a scenario, as the participants use them, for the kinematic and the dynamic model:
//  - DnmpcAgent: one robot's DNMPC (leader or follower by its rank); the DDS agent node wraps one.
//  - CnmpcTeam: the centralized controller for the team; the DDS cnmpc node wraps one.
//  - TeamController: the in-process team (all DnmpcAgents in priority order with the handoff, or one
//    CnmpcTeam), used by `coop run --transport inproc`. When one agent has no plan left (stopped), every
//    agent is commanded to stop: the team holds the object still rather than drag a stopped robot.
// What an agent is commanded (its input): the kinematic model's joint rates q'; the dynamic DNMPC's joint
// accelerations q''; the dynamic CNMPC's object acceleration x_o'' (5, the same for every agent: each
// robot's inner loop turns it into its torques, model/torque_law.hpp). The dynamic model's stop input brakes:
// q'' = -q'/h (DNMPC), x_o'' = -x_o'/h (CNMPC), within the input bounds.
#include <memory>
#include <string>
#include <vector>

#include "coop/control/kinematic_problems.hpp"
#include "coop/control/mpc.hpp"
#include "coop/control/state_estimator.hpp"
#include "coop/policy/command_latency.hpp"
#include "coop/scenario/scenario.hpp"

namespace coop::control {

/// Whether the scenario's controllers plan over the command latency: the real-time clock with
/// controller.latency_compensation.
bool compensates_latency(const scenario::Scenario& scenario);
/// The command latency a participant of the scenario measures: its median step over the last 16, the whole
/// latency at most half a period (a DNMPC follower waits that long for the plans before it moves them on;
/// longer is a stall).
policy::CommandLatency command_latency(const scenario::Scenario& scenario);

class DnmpcAgent {
 public:
  /// Agent `index` of the scenario (its rank is its priority).
  DnmpcAgent(const scenario::Scenario& scenario, int index);
  int id() const { return id_; }
  int rank() const { return rank_; }
  bool is_leader() const { return rank_ == 1; }
  /// Higher-ranked agents whose bases this one avoids (their indices in the scenario), in rank order.
  const std::vector<int>& avoided_agents() const { return avoided_; }
  /// Higher-ranked agents but the leader whose object plans this follower's grasp couples to as well as the
  /// leader's (their indices in the scenario), in rank order: every higher-ranked one, so that every pair of
  /// agents is within the coupling bound (with the leader's plan alone two followers could part by twice it).
  const std::vector<int>& coupled_agents() const { return coupled_; }

  /// One period: `state` is this agent's measured state (q, or [q; q'] for the dynamic model); `leader` the
  /// leader's plan of this period (followers); `higher` the plans of avoided_agents(), `coupled` those of
  /// coupled_agents() (same order). Returns this agent's plan. With controller.estimator or
  /// controller.measurement_delay the plan starts from the estimate (planned_from()), and the plan's command
  /// counts as the input applied over the period.
  const Plan& step(const VectorXd& state, const policy::ObjectPlan* leader, const std::vector<const policy::ObjectPlan*>& higher,
                   const std::vector<const policy::ObjectPlan*>& coupled = {});
  /// The command latency the next steps plan over (the real-time clock with controller.latency_compensation,
  /// policy::CommandLatency; 0 until set), in [0, h/2]: each step plans from the state predicted to the instant
  /// its command acts, latency after the measured one, and its first stage spans the rest of the period, so that
  /// stage 1 is the next sample's instant, as every other agent's stage 1 (the plans stay on the samples' grid).
  /// Set it before step(); it moves stage 0 alone, which the real-time iteration's preparation leaves to the
  /// step.
  void plan_latency(double latency_s);
  /// The state the last step planned from: the measurement, or the estimator's estimate.
  const VectorXd& planned_from() const { return planned_from_; }
  /// The input to apply for `plan` at `state`: its first input, or (stopped) the stop input.
  VectorXd command(const Plan& plan, const VectorXd& state) const;
  /// The stop input at `state`: zero rates (kinematic), or the braking q'' = -q'/h within the bounds (dynamic).
  VectorXd stop_input(const VectorXd& state) const;
  /// The next step's work that needs neither the state nor the plans (MpcController::prepare): call it after
  /// a step's outputs are out, and the next step after the leader's plan comes is the feedback alone.
  void prepare() { active().prepare(); }
  policy::ObjectPlan object_plan() const;
  const AgentProblem& problem() const;
  /// A follower whose hard-coupled problem fails while it is at most this many coupling tolerances off the
  /// leader's plan (e.g. it stood for a period whose command was lost) plans with the coupling relaxed until
  /// it meets the bound again; farther off (a grasp lost, a wrong measurement) it stops.
  static constexpr double kRecoveryBound = 3.0;
  /// Steps planned by the recovery (the coupling relaxed) since the start.
  int recovery_steps() const { return recovery_steps_; }

 private:
  int id_, rank_;
  bool dynamic_;
  double sampling_time_s_;
  VectorXd input_min_, input_max_;
  std::vector<int> avoided_, coupled_;
  model::AgentModel model_;
  MpcController& active() { return recovering_ ? *recovery_ : *mpc_; }
  const MpcController& active() const { return recovering_ ? *recovery_ : *mpc_; }
  const Plan& recover(const VectorXd& state);
  const Plan& plan_from(const VectorXd& state, const policy::ObjectPlan* leader, const std::vector<const policy::ObjectPlan*>& higher,
                        const std::vector<const policy::ObjectPlan*>& coupled);
  bool may_recover(const VectorXd& state, const policy::ObjectPlan& leader) const;

  std::unique_ptr<MpcController> mpc_;
  AgentProblem* problem_;  // owned by mpc_
  // a follower with hard coupling: the same problem with the coupling as an exact L1 penalty, which is
  // feasible from any state; it plans while the hard one cannot (a follower left behind), until its plan
  // meets the coupling bound again
  std::unique_ptr<MpcController> recovery_;
  AgentProblem* recovery_problem_ = nullptr;  // owned by recovery_
  PoseTolerance recovery_bound_;  // the farthest off the leader's plan (now) the follower recovers from
  bool recovering_ = false;
  bool hand_back_ = false;  // the recovery's last plan met the bound: the next step is the hard problem's
  int recovery_steps_ = 0;
  std::unique_ptr<StateEstimator> estimator_;  // null: the measurement as it is
  double latency_s_ = 0.0;                     // plan_latency()
  VectorXd planned_from_;
};

class CnmpcTeam {
 public:
  explicit CnmpcTeam(const scenario::Scenario& scenario);
  /// One period from the agents' measured states (q, and q' for the dynamic model); returns every agent's
  /// input: its joint rates (kinematic), or the object's acceleration (dynamic).
  std::vector<VectorXd> step(const std::vector<VectorXd>& q, const std::vector<VectorXd>& qd = {});
  /// As DnmpcAgent::plan_latency.
  void plan_latency(double latency_s);
  /// The plan's object trajectory as the record and the DDS plan carry it (velocities: the dynamic model's).
  policy::ObjectPlan object_plan() const;
  /// The next step's work that needs no state (MpcController::prepare).
  void prepare() { mpc_->prepare(); }
  const Plan& plan() const { return mpc_->plan(); }
  const TeamProblem& problem() const { return *problem_; }
  /// The object pose the team's states imply: the mean of the agents' (the kinematic plant's convention).
  static model::Pose5 mean_object_pose(const std::vector<model::AgentModel>& models, const std::vector<VectorXd>& q);
  /// The object's pose rate they imply: the mean of J_i q_i'.
  static model::Pose5 mean_object_velocity(const std::vector<model::AgentModel>& models, const std::vector<VectorXd>& q,
                                           const std::vector<VectorXd>& qd);

 private:
  bool dynamic_;
  double sampling_time_s_;
  VectorXd input_min_, input_max_;
  std::vector<model::AgentModel> models_;
  std::vector<VectorXd> rate_min_, rate_max_;
  std::unique_ptr<MpcController> mpc_;
  TeamProblem* problem_;  // owned by mpc_
  std::unique_ptr<StateEstimator> estimator_;  // null: the measurement as it is
  double latency_s_ = 0.0;                     // plan_latency()
};

/// Commands of one period for the whole team, with what each controller did.
struct TeamCommand {
  std::vector<VectorXd> inputs;               ///< per agent (scenario order): what it is commanded (see the top)
  std::vector<policy::SolveReport> reports;           ///< per controller, with its predicted object trajectory
};

class TeamController {
 public:
  explicit TeamController(const scenario::Scenario& scenario);
  /// One period from the agents' measured q (and q' for the dynamic model).
  TeamCommand step(const std::vector<VectorXd>& q, const std::vector<VectorXd>& qd = {});
  /// Each controller plans over its agents' command latency (DnmpcAgent::plan_latency), per agent in scenario
  /// order (the CNMPC's commands go out together: one latency for all): the in-process team under known
  /// latencies (tests).
  void plan_latency(const std::vector<double>& latency_s);

 private:
  scenario::Scheme scheme_;
  bool dynamic_;
  std::vector<std::unique_ptr<DnmpcAgent>> agents_;  // in rank order
  std::vector<int> order_;                           // scenario index of rank r
  std::unique_ptr<CnmpcTeam> cnmpc_;
  std::vector<int> ids_;
};

/// Ipopt settings from a scenario's controller options. The time budget: controller.time_budget if set, else
/// the sampling time on the real-time clock and none (iterations only, deterministic) in lock-step.
ocp::IpoptSettings ipopt_settings(const scenario::Scenario& scenario);
/// The solver the scenario chooses (controller.solver), with Ipopt's settings for its start-up and fallback.
SolverSettings solver_settings(const scenario::Scenario& scenario);

}  // namespace coop::control
