#pragma once
// The thesis' kinematic OCPs as StageProblems (model.md; thesis 3.1.2 and 3.2.2).
//
// AgentProblem (DNMPC, one agent i):  x = q_i, u = qdot_i, x_{k+1} = x_k + h u_k (exact for q' = u),
//   l_k = |x_k - q_des|^2_Q + |u_k|^2_R,  l_N = |x_N - q_des|^2_P (or _W: config terminal_weight).
//   Path and terminal constraints (k >= 1; x_0 is the measurement):
//     obstacles   h_o(k_i(x)) >= 0                  object sphere vs each obstacle (leader and followers)
//     singularity w(x) >= w_min                      arm manipulability (when w_min > 0; else bounds only)
//     coupling    |k_i(x_k) - x_oj(k)| <= eps        componentwise, followers only: x_o1 is the leader's plan, and
//                                                   x_oj those of the other higher-ranked agents (coupled_plans)
//     agents      h(A_i(x_k), A_j(k)) >= 0           against each higher-ranked agent's predicted base
//     agent-obst  h(A_i(x_k), O) >= 0                when the agent has a bounding ellipsoid
//   and at stages k < N (a leader, when configured): each follower's joint rates for the planned object twist
//   J_i(x_k) u_k within its share of the follower's bounds (control/follower_rates.hpp)
// TeamProblem (CNMPC):  x = [x_o, q_1 .. q_N], u = object twist,
//   x_o' = u (exact), q_i' = J_i^+(q_i) u (RK4 or Euler over one step, selectable),
//   l_k = |x_k - x_des|^2_Q + |u_k|^2_R,  l_N = |x_N - x_des|^2_P (or _W: config terminal_weight).
//   Constraints: joint rates J_i^+(q_i(k)) u_k within agent i's input bounds (k < N); obstacles on every
//   agent's implied object pose k_i(q_i) (as the plant is judged; x_o may drift from them within the
//   horizon) and singularity per agent (k >= 1).
// Order 2 (the dynamic OCPs) may add the agents' torques within their limits at every stage k < N
// (config torque_rows, control/torque_rows.hpp).
// Second derivatives are exact: hand-written for the kinematics, forward AD (Dual2T) for the pseudo-inverse
// flow and the manipulability; the torque rows' curvature alone is left out (torque_rows.hpp).
#include <optional>
#include <vector>

#include "coop/control/constraint_terms.hpp"
#include "coop/control/follower_rates.hpp"
#include "coop/control/torque_rows.hpp"
#include "coop/model/agent.hpp"
#include "coop/model/geometry.hpp"
#include "coop/ocp/stage_problem.hpp"

namespace coop::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct SoftConstraints {
  bool coupling = false;   ///< relax the followers' coupling rows by the L1 penalty
  bool obstacles = false;  ///< relax the obstacle rows by the L1 penalty
  double penalty = 1e3;    ///< cost per unit of violation
};

struct AgentProblemConfig {
  explicit AgentProblemConfig(model::AgentModel agent) : model(std::move(agent)) {}
  model::AgentModel model;
  /// 1: x = q, u = q' (the kinematic DNMPC); 2: x = [q; q'], u = q'' (the dynamic DNMPC, thesis 3.2.1, with
  /// the exact discretization q+ = q + h q' + h^2/2 u, q'+ = q' + h u)
  int order = 1;
  int horizon = 3;
  double sampling_time_s = 0.1;
  VectorXd goal;                                ///< q_des, n (order 2: the goal state is [q_des; 0])
  VectorXd Q, P;                                ///< order x n
  VectorXd R;                                   ///< n
  /// Empty: the terminal cost is |x_N - x_des|^2_diag(P); else its weight, order n square (e.g. the Riccati
  /// one, control/terminal_cost.hpp)
  MatrixXd terminal_weight;
  VectorXd state_min, state_max, input_min, input_max;
  std::vector<model::Ellipsoid> obstacles;
  double object_radius_m = 0.0;
  bool follower = false;                        ///< couples to the leader's object plan
  /// Followers: how many object plans the grasp couples to, the leader's and then the other higher-ranked
  /// agents' in rank order (1: the leader's alone)
  int coupled_plans = 1;
  PoseTolerance coupling;
  PoseTolerance velocity_coupling;              ///< order 2 followers: |J_i(q) q' - v_o1(k)| (m/s, rad/s)
  double min_arm_manipulability = 0.0;          ///< 0: singularity avoided by the state bounds only
  SoftConstraints soft;
  std::optional<model::AgentBound> bound;       ///< this agent's bounding ellipsoid
  std::vector<model::AgentBound> higher_ranked_bounds;  ///< one per higher-ranked agent to avoid
  /// Order 2: the agent's torques within its limits at every stage k < N (the rows after all others).
  std::optional<TorqueRows> torque_rows;
  /// Order 1 leaders: the joint rates each follower needs for the object twist planned at every stage k < N,
  /// within its share of the follower's bounds (control/follower_rates.hpp; the rows after all others).
  std::vector<FollowerRates> follower_rates;
};

class AgentProblem : public ocp::StageProblem {
 public:
  explicit AgentProblem(AgentProblemConfig config);
  /// A copy has terms of its own (they point into its config), with the same parameters (plans, bases).
  AgentProblem(const AgentProblem& other);
  AgentProblem& operator=(const AgentProblem&) = delete;
  const AgentProblemConfig& config() const { return config_; }
  /// x_des: [q_des] (order 1), [q_des; 0] (order 2)
  const VectorXd& goal_state() const { return goal_state_; }

  /// The leader's predicted object poses k = 0 .. N for this cycle (followers), and for order 2 their rates.
  void set_leader_plan(const std::vector<model::Pose5>& object_poses, const std::vector<model::Pose5>& object_velocities = {});
  /// Coupled plan `which` >= 1 (a higher-ranked agent's but the leader's, config().coupled_plans): its object
  /// poses k = 0 .. N for this cycle.
  void set_coupled_plan(int which, const std::vector<model::Pose5>& object_poses);
  /// Each higher-ranked agent's predicted base [xB, yB, psiB], k = 0 .. N.
  void set_higher_ranked_bases(const std::vector<std::vector<Eigen::Vector3d>>& bases);
  /// The first stage's step (s, in (0, sampling time]): the time from the instant this plan's command acts to
  /// the next sample, the sampling time less the command latency (the real-time clock's compensation,
  /// control::DnmpcAgent::plan_latency); every other stage spans the sampling time. It moves stage 0 alone,
  /// which every solve evaluates at its measurement (a real-time iteration's preparation stays valid).
  void set_first_step(double step_s);
  double first_step() const { return first_step_s_; }

  int state_dim() const override { return config_.order * n_; }
  int input_dim() const override { return n_; }
  int horizon() const override { return config_.horizon; }
  int constraint_dim(int stage) const override;
  ocp::ConstraintBounds constraint_bounds(int stage) const override;
  void state_bounds(int stage, VectorXd& lo, VectorXd& hi) const override;
  void input_bounds(int stage, VectorXd& lo, VectorXd& hi) const override;
  double soft_penalty() const override { return config_.soft.penalty; }
  void evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageData& data,
                ocp::StageValues& out) const override;
  void lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, double cost_weight,
                          const ocp::ConstVec& dyn_mult, const ocp::ConstVec& con_mult, ocp::StageData& data,
                          MatrixXd& hessian) const override;
  /// The constraint terms of stages k >= 1 (after the velocity-coupling rows of an order-2 follower).
  const StageConstraints& constraints() const { return constraints_; }
  /// Rows of stages k >= 1 before the terms: the velocity coupling J_i(q) q' - v_o1(k) (order-2 followers).
  int velocity_coupling_rows() const { return config_.order == 2 && config_.follower ? model::kPoseDim : 0; }
  /// The torque rows of a stage (k < N, with config().torque_rows), after every other row.
  int torque_rows(int stage) const { return config_.torque_rows && stage < config_.horizon ? n_ : 0; }
  /// The follower-rate rows of a stage (k < N, with config().follower_rates), after every other row.
  int follower_rate_rows(int stage) const { return follower_rates_ && stage < config_.horizon ? follower_rates_->rows() : 0; }
  /// The leader's plan moves the coupling rows' values only; the other agents' bases move derivatives.
  unsigned long value_parameter_version() const override { return plan_version_; }
  unsigned long derivative_parameter_version() const override { return bases_version_; }
  /// True without agents to avoid: the stages k = 1 .. N-1 then differ only in the leader's plan (the
  /// coupling rows, refreshed); the other agents' predicted bases move a stage's derivatives.
  bool stages_alike() const override { return agent_agent_ == nullptr; }
  void refresh_parameter_rows(int stage, const ocp::ConstVec& x, ocp::StageData& data, ocp::StageValues& out) const override;

 private:
  AgentProblemConfig config_;
  int n_;
  VectorXd goal_state_;
  StageConstraints constraints_;
  CouplingTerm* coupling_ = nullptr;       // in constraints_ (followers)
  AgentAgentTerm* agent_agent_ = nullptr;  // in constraints_ (with a bound and agents to avoid)
  unsigned long plan_version_ = 0, bases_version_ = 0;
  std::vector<model::Pose5> leader_velocities_;  // order-2 followers: v_o1(k), k = 0 .. N
  std::optional<FollowerRateRows> follower_rates_;
  double first_step_s_;
};

enum class Integrator { rk4, euler };

struct TeamProblemConfig {
  std::vector<model::AgentModel> agents;
  /// 1: x = [x_o, q_1..q_N], u = the object's twist (kinematic); 2: x = [x_o, v_o, q_1..q_N], u = the object's
  /// acceleration (the dynamic CNMPC, thesis 3.1.1): x_o, v_o exact, q_i' = J_i^+(q_i) (v_o + t u) over the step
  int order = 1;
  int horizon = 3;
  double sampling_time_s = 0.1;
  model::Pose5 object_goal = model::Pose5::Zero();
  std::vector<VectorXd> agent_goals;
  VectorXd Q, P;                 ///< 5 order + sum n_i
  VectorXd R;                    ///< 5
  MatrixXd terminal_weight;      ///< empty: diag(P); else the terminal cost's weight, nx square
  VectorXd input_min, input_max; ///< 5: the object's twist (order 1) or acceleration (order 2)
  std::vector<VectorXd> state_min, state_max;  ///< per agent, n_i each
  std::vector<VectorXd> rate_min, rate_max;    ///< order 1: per agent, n_i each, rows J_i^+ u within them (k < N)
  std::vector<model::Ellipsoid> obstacles;
  double object_radius_m = 0.0;
  double min_arm_manipulability = 0.0;
  SoftConstraints soft;
  Integrator integrator = Integrator::euler;
  /// Order 2: empty, or one per agent: its torques (its law on q_i and the predicted q_i' = J_i^+ v_o) within
  /// its limits at every stage k < N (the first rows of those stages).
  std::vector<TorqueRows> torque_rows;
};

class TeamProblem : public ocp::StageProblem {
 public:
  explicit TeamProblem(TeamProblemConfig config);
  TeamProblem(const TeamProblem& other) : TeamProblem(other.config_) {}  ///< terms of its own
  TeamProblem& operator=(const TeamProblem&) = delete;
  const TeamProblemConfig& config() const { return config_; }
  /// x_des: [x_o,des; (0;) q_1,des .. q_N,des]
  const VectorXd& goal_state() const { return goal_state_; }
  int agent_offset(int agent) const { return offsets_[agent]; }
  /// The first stage's step (s, in (0, sampling time]): the time from the instant this plan's command acts to
  /// the next sample, the sampling time less the command latency (the real-time clock's compensation,
  /// control::CnmpcTeam::plan_latency); every other stage spans the sampling time. It moves stage 0 alone,
  /// which every solve evaluates at its measurement (a real-time iteration's preparation stays valid).
  void set_first_step(double step_s);
  double first_step() const { return first_step_s_; }

  int state_dim() const override { return nx_; }
  int input_dim() const override { return model::kPoseDim; }
  /// The object's block, then each agent's joints: the stages are block-arrow in them (each agent's flow and
  /// rows on its own joints and the shared input). The dynamic model's agent flows also take the object's
  /// velocity, so its QP finds A not block diagonal and stays dense.
  std::vector<int> state_blocks() const override;
  /// True: the stages k = 1 .. N-1 differ in nothing (the same step, cost, rows: obstacles and singularities
  /// have no parameters), so the real-time iteration moves their post-step evaluation on (ocp::SqpSolver).
  bool stages_alike() const override { return true; }
  int horizon() const override { return config_.horizon; }
  int constraint_dim(int stage) const override;
  ocp::ConstraintBounds constraint_bounds(int stage) const override;
  void state_bounds(int stage, VectorXd& lo, VectorXd& hi) const override;
  void input_bounds(int stage, VectorXd& lo, VectorXd& hi) const override;
  double soft_penalty() const override { return config_.soft.penalty; }
  std::unique_ptr<ocp::StageData> make_data(int stage) const override;
  void evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageData& data,
                ocp::StageValues& out) const override;
  void lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, double cost_weight,
                          const ocp::ConstVec& dyn_mult, const ocp::ConstVec& con_mult, ocp::StageData& data,
                          MatrixXd& hessian) const override;
  /// The constraint terms of stages k >= 1, after the joint-rate rows (order 1) or the torque rows (order 2,
  /// with config().torque_rows) of stages k < N.
  const StageConstraints& constraints() const { return *constraints_; }
  /// The joint-rate or torque rows of a stage, before the terms.
  int input_rows(int stage) const;
  /// Where the object's pose rate starts in x (order 2), and the agents' joints.
  static constexpr int object_velocity_offset() { return model::kPoseDim; }

  /// Agent i's joint rates for the object twist u at q_i (the pseudo-inverse map).
  VectorXd joint_rates(int agent, const VectorXd& q, const VectorXd& twist) const;

  /// One agent's flow over a step and its rate map with exact derivatives w.r.t. the flow's inputs [q_i; u]
  /// (order 1) or [q_i; v_o; u] (order 2), cached per point in the stage's data.
  struct AgentFlow {
    VectorXd q, v, u;               ///< the point (v: order 2)
    VectorXd next, rate;            ///< Phi, J^+(q) w(0)
    MatrixXd next_jac, rate_jac;    ///< n_i x (n_i + 5 order)
    std::vector<MatrixXd> next_hess, rate_hess;  ///< per output, (n_i + 5 order) square (when has_hessians)
    double step_s = 0.0;            ///< the stage's step
    bool has_hessians = false;
  };
  /// The caller's data of one stage: the flows of its point, one per agent.
  struct StageData : ocp::StageData {
    std::vector<AgentFlow> flows;
  };
  const AgentFlow& flow(ocp::StageData& data, int stage, int agent, const ocp::ConstVec& q, const ocp::ConstVec& v,
                        const ocp::ConstVec& u, bool hessians = true) const;

 private:
  TeamProblemConfig config_;
  int nx_;
  VectorXd goal_state_;
  std::vector<int> offsets_;
  std::unique_ptr<StageConstraints> constraints_;
  double first_step_s_;
};

}  // namespace coop::control
