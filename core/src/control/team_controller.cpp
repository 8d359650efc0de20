#include "coop/control/team_controller.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "coop/control/terminal_cost.hpp"
#include "coop/core/error.hpp"
#include "coop/core/names.hpp"

namespace coop::control {

ocp::IpoptSettings ipopt_settings(const scenario::Scenario& sc) {
  ocp::IpoptSettings s;
  // Lock-step runs wait for the controllers, so a wall-clock budget would only make their result depend on
  // the machine's speed: there, unless the scenario sets one, solves are bounded by iterations alone
  // (deterministic). On the real-time clock the budget is the sampling time.
  constexpr double kLockstepBudgetS = 3600.0;
  if (sc.controller.time_budget_s > 0) {
    s.max_wall_time_s = sc.controller.time_budget_s;
  } else {
    s.max_wall_time_s = sc.simulation.clock == scenario::Clock::lockstep ? kLockstepBudgetS : sc.sampling_time_s;
  }
  s.max_iterations = sc.controller.max_iterations;
  return s;
}

SolverSettings solver_settings(const scenario::Scenario& sc) {
  SolverSettings s;
  s.kind = sc.controller.solver;
  s.ipopt = ipopt_settings(sc);
  s.sqp.max_wall_time_s = s.ipopt.max_wall_time_s;
  // the cold first solve, on the real-time clock's default budget: as long as the participants' start-up
  // timeout (the sim's cycle 0 waits that long); a budget the scenario sets applies to every solve
  if (sc.controller.time_budget_s <= 0) s.startup_time_budget_s = 30.0;
  s.sqp.max_iterations = sc.controller.max_iterations;
  // the real-time iteration takes one Gauss-Newton step per sample (as acados' RTI); converged SQP the exact
  // Hessian (quadratic convergence)
  s.sqp.hessian = s.kind == ocp::SolverKind::rti ? ocp::SqpHessian::gauss_newton : ocp::SqpHessian::exact;
  if (s.kind == ocp::SolverKind::rti) s.sqp.qp = ocp::real_time_qp_settings();
  // each DNMPC agent's QP from its last one moved on: a third fewer interior-point iterations; the CNMPC's
  // central cold start does as well on its own (docs/ocp.md)
  s.sqp.warm_start_qp = sc.scheme == scenario::Scheme::dnmpc;
  return s;
}

bool compensates_latency(const scenario::Scenario& sc) {
  return sc.simulation.clock == scenario::Clock::realtime && sc.controller.latency_compensation;
}

policy::CommandLatency command_latency(const scenario::Scenario& sc) { return policy::CommandLatency(16, 0.5 * sc.sampling_time_s); }

namespace {

// a latency the controller may plan over: with the compensation on, in [0, half a period]
void check_latency(const std::string& who, bool compensates, double latency_s, double sampling_time_s) {
  if (latency_s != 0.0 && !compensates) throw Error(who + ": a command latency to plan over, but the scenario does not compensate one");
  if (!(latency_s >= 0.0 && latency_s <= 0.5 * sampling_time_s))
    throw Error(who + ": the command latency must be in [0, half the sampling time], got " + std::to_string(latency_s) + " s");
}

}  // namespace

void DnmpcAgent::plan_latency(double latency_s) {
  check_latency("DnmpcAgent " + std::to_string(id_), estimator_ != nullptr, latency_s, sampling_time_s_);
  latency_s_ = latency_s;
  problem_->set_first_step(sampling_time_s_ - latency_s);
  if (recovery_problem_) recovery_problem_->set_first_step(sampling_time_s_ - latency_s);
}

void CnmpcTeam::plan_latency(double latency_s) {
  check_latency("CnmpcTeam", estimator_ != nullptr, latency_s, sampling_time_s_);
  latency_s_ = latency_s;
  problem_->set_first_step(sampling_time_s_ - latency_s);
}

namespace {

// the agents' torque limits as OCP rows (controller.torque_rows), each on its law with the controller's parameters
std::vector<TorqueRows> torque_rows_of(const scenario::Scenario& sc) {
  std::vector<TorqueRows> rows;
  if (sc.model != scenario::Model::dynamic || !sc.controller.torque_rows) return rows;
  const model::TeamDynamics controller = sc.team_dynamics(sc.controller.model_scale);
  const auto input = sc.scheme == scenario::Scheme::cnmpc ? model::TorqueInput::object_acceleration : model::TorqueInput::joint_acceleration;
  for (std::size_t i = 0; i < sc.agents.size(); ++i) {
    const auto& d = *sc.agents[i].dynamics;
    const double keep = 1.0 - sc.controller.torque_headroom;  // the rest is the inner loop's, for its feedback
    rows.emplace_back(model::TorqueLaw(controller.agents()[i], controller.object(), d.load_share, sc.controller.null_space_gain), input,
                      keep * d.torque_min, keep * d.torque_max);
  }
  return rows;
}


SoftConstraints soft_of(const scenario::Scenario& sc) {
  return {sc.controller.soft_coupling, sc.controller.soft_obstacles, sc.controller.soft_penalty};
}

// the state bounds the controllers keep: the scenario's, tightened by controller.state_margin where finite
VectorXd tightened(const VectorXd& bound, double margin) { return (bound.array() + margin).matrix(); }

VectorXd clamp(const VectorXd& v, const VectorXd& lo, const VectorXd& hi) {
  VectorXd out(v.size());
  for (int i = 0; i < v.size(); ++i) out(i) = std::isfinite(v(i)) ? std::clamp(v(i), lo(i), hi(i)) : 0.0;
  return out;
}

// x+ = F(x, u) over a whole period by stage 0 of a copy of `problem`: the controller's own prediction model,
// for its estimator (the copy's first step stays the sampling time while the controller's follows the latency)
template <class Problem>
std::function<VectorXd(const VectorXd&, const VectorXd&)> stage_dynamics(const Problem& problem) {
  auto model = std::make_shared<const Problem>(problem);
  return [model](const VectorXd& x, const VectorXd& u) {
    auto data = model->make_data(0);
    auto values = ocp::StageValues::sized(model->state_dim(), model->input_dim(), model->constraint_dim(0), false);
    model->evaluate(0, x, u, *data, values);
    return VectorXd(values.next);
  };
}

// controller.terminal_cost: riccati: the terminal weight of the problem `config` makes, from its own
// linearization at its goal (control/terminal_cost.hpp)
template <class Problem, class Config>
void set_riccati_weight(Config& config) {
  const Problem linearized(config);
  config.terminal_weight = riccati_terminal_weight(linearized, linearized.goal_state(), config.Q, config.R, config.P);
}

// the scenario indices of the agents ranked above `rank` that `pick` takes, in rank order
template <class Pick>
std::vector<int> higher_ranked(const scenario::Scenario& sc, int rank, Pick pick) {
  std::vector<std::pair<int, int>> higher;  // (rank, index)
  for (int j = 0; j < static_cast<int>(sc.agents.size()); ++j)
    if (sc.agents[j].priority < rank && pick(sc.agents[j])) higher.emplace_back(sc.agents[j].priority, j);
  std::sort(higher.begin(), higher.end());
  std::vector<int> out;
  for (const auto& [r, j] : higher) out.push_back(j);
  return out;
}

// one agent's q: the base's positions, then angles (model::kBasePositions)
VectorXd per_coordinate(int dof, const scenario::Tolerance& t) {
  VectorXd v = VectorXd::Constant(dof, t.angle_rad);
  v.head(model::kBasePositions).setConstant(t.position_m);
  return v;
}

// The estimator the scenario asks for (a filter, a measurement delay, the command latency), or none. `q_slots`: where each agent's q is in the controller's state
// (the rest is taken as measured: rates, or derived by `derive`).
template <class Problem>
std::unique_ptr<StateEstimator> make_estimator(const scenario::Scenario& sc, const Problem& problem,
                                               const std::vector<std::pair<int, int>>& q_slots,
                                               std::function<void(VectorXd&)> derive) {
  const auto& spec = sc.controller;
  const int delay = static_cast<int>(std::lround(spec.measurement_delay_s / sc.sampling_time_s));
  if (!spec.estimator && delay == 0 && !compensates_latency(sc)) return nullptr;
  StateEstimatorConfig c;
  c.sampling_time_s = sc.sampling_time_s;
  c.predict = stage_dynamics(problem);
  c.input_dim = problem.input_dim();
  c.delay_periods = delay;
  c.derive = std::move(derive);
  if (spec.estimator) {
    const scenario::Tolerance measured =
        spec.estimator->measurement_std.value_or(scenario::Tolerance{sc.simulation.position_noise_std_m, sc.simulation.angle_noise_std_rad});
    c.measurement_std.setZero(problem.state_dim());
    c.process_std.setZero(problem.state_dim());
    for (const auto& [offset, dof] : q_slots) {
      c.measurement_std.segment(offset, dof) = per_coordinate(dof, measured);
      c.process_std.segment(offset, dof) = per_coordinate(dof, spec.estimator->process_std);
    }
  }
  return std::make_unique<StateEstimator>(std::move(c));
}

}  // namespace

// ---------------------------------------------------------------------------------------------- DNMPC

DnmpcAgent::DnmpcAgent(const scenario::Scenario& sc, int index)
    : id_(sc.agents.at(index).id),
      rank_(sc.agents.at(index).priority),
      dynamic_(sc.model == scenario::Model::dynamic),
      sampling_time_s_(sc.sampling_time_s),
      input_min_(sc.agents.at(index).input_min),
      input_max_(sc.agents.at(index).input_max),
      model_(sc.agent_models().at(index)) {
  const scenario::AgentSpec& spec = sc.agents[index];
  AgentProblemConfig c(model_);
  c.order = dynamic_ ? 2 : 1;
  c.horizon = sc.horizon;
  c.sampling_time_s = sc.sampling_time_s;
  c.goal = spec.goal;
  c.Q = spec.Q;
  c.P = spec.P;
  c.R = spec.R;
  c.state_min = tightened(spec.state_min, sc.controller.state_margin);
  c.state_max = tightened(spec.state_max, -sc.controller.state_margin);
  c.input_min = spec.input_min;
  c.input_max = spec.input_max;
  c.obstacles = sc.obstacles;
  c.object_radius_m = sc.object.bounding_radius_m + sc.controller.obstacle_margin_m;
  c.follower = rank_ > 1;
  if (c.follower) {
    if (!sc.coupling_tolerance) throw Error("DnmpcAgent: a follower needs the coupling tolerance");
    c.coupling = {sc.coupling_tolerance->position_m, sc.coupling_tolerance->angle_rad};
    if (dynamic_) {
      if (!sc.coupling_velocity_tolerance) throw Error("DnmpcAgent: a dynamic follower needs the velocity coupling tolerance");
      c.velocity_coupling = {sc.coupling_velocity_tolerance->position_m, sc.coupling_velocity_tolerance->angle_rad};
    }
  }
  if (sc.controller.singularity_margin > 0) c.min_arm_manipulability = model_.manipulability_for_margin(sc.controller.singularity_margin);
  c.soft = soft_of(sc);
  if (auto rows = torque_rows_of(sc); !rows.empty()) c.torque_rows = rows[index];
  c.bound = spec.bound;
  if (spec.bound) {  // every higher-ranked agent with a bound, in rank order
    avoided_ = higher_ranked(sc, rank_, [&](const scenario::AgentSpec& a) { return a.bound.has_value(); });
    for (int j : avoided_) c.higher_ranked_bounds.push_back(*sc.agents[j].bound);
  }
  if (c.follower) {  // every higher-ranked agent but the leader, in rank order
    coupled_ = higher_ranked(sc, rank_, [](const scenario::AgentSpec& a) { return a.priority != 1; });
    c.coupled_plans = 1 + static_cast<int>(coupled_.size());
  }
  if (!c.follower && sc.controller.follower_rate_share > 0.0) {  // every follower's rates for the planned twist
    const auto models = sc.agent_models();
    for (std::size_t j = 0; j < sc.agents.size(); ++j)
      if (static_cast<int>(j) != index) try {
          c.follower_rates.push_back(follower_rates(model_, spec.initial, models[j], sc.agents[j].initial, sc.agents[j].input_min,
                                                    sc.agents[j].input_max, sc.controller.follower_rate_share));
        } catch (const Error& e) {
          throw Error("controller.follower_rate_share: agent " + std::to_string(sc.agents[j].id) + ": " + e.what());
        }
  }
  if (sc.controller.terminal_cost == scenario::TerminalCost::riccati) set_riccati_weight<AgentProblem>(c);
  if (c.follower && !c.soft.coupling) {
    AgentProblemConfig relaxed = c;
    relaxed.soft.coupling = true;
    auto problem = std::make_unique<AgentProblem>(std::move(relaxed));
    recovery_problem_ = problem.get();
    SolverSettings settings = solver_settings(sc);
    settings.startup_time_budget_s = 0.0;  // it starts mid-run: the period's budget
    recovery_ = std::make_unique<MpcController>(std::move(problem), settings);
    recovery_bound_ = {kRecoveryBound * c.coupling.position_m, kRecoveryBound * c.coupling.angle_rad};
  }
  auto problem = std::make_unique<AgentProblem>(std::move(c));
  problem_ = problem.get();
  mpc_ = std::make_unique<MpcController>(std::move(problem), solver_settings(sc));
  estimator_ = make_estimator(sc, *problem_, {{0, model_.dof()}}, {});
}

const AgentProblem& DnmpcAgent::problem() const { return *problem_; }

namespace {

// the largest coupling violation (m or rad) at which the relaxed plan counts as meeting the hard bound
constexpr double kCouplingMet = 1e-6;

}  // namespace

bool DnmpcAgent::may_recover(const VectorXd& state, const policy::ObjectPlan& leader) const {
  const model::Pose5 off = model_.object_pose(state.head(model_.dof())) - leader.object_poses.front();
  return off.head<3>().cwiseAbs().maxCoeff() <= recovery_bound_.position_m &&
         off.tail<2>().cwiseAbs().maxCoeff() <= recovery_bound_.angle_rad;
}

const Plan& DnmpcAgent::recover(const VectorXd& state) {
  ++recovery_steps_;
  const Plan& plan = recovery_->step(state);
  if (!plan.result.usable()) return plan;  // moved on or stopped, as any failed solve
  if (plan.result.max_slack > kCouplingMet) {
    recovery_->label_plan(policy::PlanSource::recovering);
  } else {
    hand_back_ = true;
  }
  return plan;
}

const Plan& DnmpcAgent::step(const VectorXd& measured, const policy::ObjectPlan* leader, const std::vector<const policy::ObjectPlan*>& higher,
                             const std::vector<const policy::ObjectPlan*>& coupled) {
  planned_from_ = estimator_ ? estimator_->estimate(measured, latency_s_) : measured;
  const Plan& plan = plan_from(planned_from_, leader, higher, coupled);
  if (estimator_) estimator_->applied(command(plan, planned_from_));
  return plan;
}

const Plan& DnmpcAgent::plan_from(const VectorXd& state, const policy::ObjectPlan* leader, const std::vector<const policy::ObjectPlan*>& higher,
                                  const std::vector<const policy::ObjectPlan*>& coupled) {
  if (!is_leader()) {
    if (leader == nullptr) throw Error("DnmpcAgent " + std::to_string(id_) + ": a follower needs the leader's plan");
    if (coupled.size() != coupled_.size())
      throw Error("DnmpcAgent " + std::to_string(id_) + ": expected " + std::to_string(coupled_.size()) +
                  " coupled higher-ranked plans, got " + std::to_string(coupled.size()));
    for (AgentProblem* p : {problem_, recovery_problem_}) {
      if (!p) continue;
      p->set_leader_plan(leader->object_poses, leader->object_velocities);
      for (std::size_t j = 0; j < coupled.size(); ++j) p->set_coupled_plan(static_cast<int>(j) + 1, coupled[j]->object_poses);
    }
  }
  if (higher.size() != avoided_.size())
    throw Error("DnmpcAgent " + std::to_string(id_) + ": expected " + std::to_string(avoided_.size()) +
                " higher-ranked plans, got " + std::to_string(higher.size()));
  if (!higher.empty()) {
    std::vector<std::vector<Eigen::Vector3d>> bases;
    for (const policy::ObjectPlan* p : higher) bases.push_back(p->base_poses);
    problem_->set_higher_ranked_bases(bases);
    if (recovery_problem_) recovery_problem_->set_higher_ranked_bases(bases);
  }
  if (hand_back_) {  // the recovery's last plan met the bound: the hard problem starts from it
    const Plan& last = recovery_->plan();
    const ocp::StageTrajectory next = ocp::StageTrajectory{last.states, last.inputs, {}, {}}.shifted();
    mpc_->set_initial_guess(next.states, next.inputs);
    recovering_ = hand_back_ = false;
  }
  if (recovering_ && !may_recover(state, *leader)) recovering_ = false;  // drifted off: the hard problem's verdict
  if (recovering_) return recover(state);
  const Plan& plan = mpc_->step(state);
  if (plan.result.usable() || !recovery_ || !may_recover(state, *leader)) return plan;
  // the hard-coupled problem failed (the follower is too far from the leader's plan to meet the bound at
  // the next stage, or its solver gave up): the relaxed one plans this step from where the hard one was
  if (!plan.inputs.empty()) recovery_->set_initial_guess(plan.states, plan.inputs);
  recovering_ = true;
  return recover(state);
}

namespace {

// the dynamic model's stop: decelerate every rate to zero within one period, within the input bounds
VectorXd braking(const VectorXd& rate, double h, const VectorXd& lo, const VectorXd& hi) { return clamp(-rate / h, lo, hi); }

}  // namespace

VectorXd DnmpcAgent::command(const Plan& plan, const VectorXd& state) const {
  return plan.source != policy::PlanSource::stopped ? plan.inputs[0] : stop_input(state);
}

VectorXd DnmpcAgent::stop_input(const VectorXd& state) const {
  const int n = model_.dof();
  return dynamic_ ? braking(state.tail(n), sampling_time_s_, input_min_, input_max_) : VectorXd::Zero(n);
}

policy::ObjectPlan DnmpcAgent::object_plan() const {
  policy::ObjectPlan p;
  p.agent_id = id_;
  p.priority_rank = rank_;
  const int n = model_.dof();
  Eigen::MatrixXd j(model::kPoseDim, n);
  for (const VectorXd& x : active().plan().states) {
    p.object_poses.push_back(model_.object_pose(x.head(n)));
    p.base_poses.push_back(x.head<3>());
    if (dynamic_) {
      model_.object_pose_jacobian(x.head(n), j);
      p.object_velocities.push_back(j * x.tail(n));
    }
  }
  return p;
}

// ---------------------------------------------------------------------------------------------- CNMPC

policy::ObjectPlan CnmpcTeam::object_plan() const {
  policy::ObjectPlan p;
  for (const VectorXd& x : mpc_->plan().states) {
    p.object_poses.push_back(x.head<model::kPoseDim>());
    p.base_poses.push_back(Eigen::Vector3d::Zero());  // the team's plan has every base; the handoff needs none
    if (dynamic_) p.object_velocities.push_back(x.segment<model::kPoseDim>(TeamProblem::object_velocity_offset()));
  }
  return p;
}

model::Pose5 CnmpcTeam::mean_object_pose(const std::vector<model::AgentModel>& models, const std::vector<VectorXd>& q) {
  model::Pose5 sum = model::Pose5::Zero();
  for (std::size_t i = 0; i < models.size(); ++i) sum += models[i].object_pose(q[i]);
  return sum / static_cast<double>(models.size());
}

model::Pose5 CnmpcTeam::mean_object_velocity(const std::vector<model::AgentModel>& models, const std::vector<VectorXd>& q,
                                             const std::vector<VectorXd>& qd) {
  model::Pose5 sum = model::Pose5::Zero();
  for (std::size_t i = 0; i < models.size(); ++i) {
    Eigen::MatrixXd j(model::kPoseDim, models[i].dof());
    models[i].object_pose_jacobian(q[i], j);
    sum += j * qd[i];
  }
  return sum / static_cast<double>(models.size());
}

CnmpcTeam::CnmpcTeam(const scenario::Scenario& sc) : dynamic_(sc.model == scenario::Model::dynamic), sampling_time_s_(sc.sampling_time_s) {
  if (!sc.cnmpc) throw Error("CnmpcTeam: the scenario has no cnmpc section");
  TeamProblemConfig c;
  c.order = dynamic_ ? 2 : 1;
  models_ = sc.agent_models();
  for (const auto& a : sc.agents) {
    c.agent_goals.push_back(a.goal);
    c.state_min.push_back(tightened(a.state_min, sc.controller.state_margin));
    c.state_max.push_back(tightened(a.state_max, -sc.controller.state_margin));
    if (!dynamic_) {  // the agents' joint rates within their bounds (the dynamic CNMPC has no such rows: 5.1.1)
      c.rate_min.push_back(a.input_min);
      c.rate_max.push_back(a.input_max);
    }
  }
  rate_min_ = c.rate_min;
  rate_max_ = c.rate_max;
  input_min_ = sc.cnmpc->input_min;
  input_max_ = sc.cnmpc->input_max;
  c.agents = models_;
  c.horizon = sc.horizon;
  c.sampling_time_s = sc.sampling_time_s;
  c.object_goal = sc.cnmpc->object_goal;
  c.Q = sc.cnmpc->Q;
  c.P = sc.cnmpc->P;
  c.R = sc.cnmpc->R;
  c.input_min = sc.cnmpc->input_min;
  c.input_max = sc.cnmpc->input_max;
  c.obstacles = sc.obstacles;
  c.object_radius_m = sc.object.bounding_radius_m + sc.controller.obstacle_margin_m;
  if (sc.controller.singularity_margin > 0)  // the agents share one arm design in the thesis; take the first's scale
    c.min_arm_manipulability = models_[0].manipulability_for_margin(sc.controller.singularity_margin);
  c.soft = soft_of(sc);
  c.integrator = sc.controller.rk4.value_or(sc.model == scenario::Model::dynamic) ? Integrator::rk4 : Integrator::euler;
  c.torque_rows = torque_rows_of(sc);
  if (sc.controller.terminal_cost == scenario::TerminalCost::riccati) set_riccati_weight<TeamProblem>(c);
  auto problem = std::make_unique<TeamProblem>(std::move(c));
  problem_ = problem.get();
  mpc_ = std::make_unique<MpcController>(std::move(problem), solver_settings(sc));
  std::vector<std::pair<int, int>> q_slots;
  for (std::size_t i = 0; i < models_.size(); ++i) q_slots.emplace_back(problem_->agent_offset(static_cast<int>(i)), models_[i].dof());
  // the object's pose is the mean of the agents' implied ones, of their estimated joints
  estimator_ = make_estimator(sc, *problem_, q_slots, [models = models_, q_slots](VectorXd& x) {
    std::vector<VectorXd> q;
    for (const auto& [o, n] : q_slots) q.push_back(x.segment(o, n));
    x.head<model::kPoseDim>() = mean_object_pose(models, q);
  });
}

std::vector<VectorXd> CnmpcTeam::step(const std::vector<VectorXd>& q, const std::vector<VectorXd>& qd) {
  if (q.size() != models_.size() || (dynamic_ && qd.size() != models_.size()))
    throw Error("CnmpcTeam: expected " + std::to_string(models_.size()) + " agent states" + (dynamic_ ? " and rates" : ""));
  VectorXd x(problem_->state_dim());
  x.head<model::kPoseDim>() = mean_object_pose(models_, q);
  model::Pose5 v = model::Pose5::Zero();
  if (dynamic_) {
    v = mean_object_velocity(models_, q, qd);
    x.segment<model::kPoseDim>(TeamProblem::object_velocity_offset()) = v;
  }
  for (std::size_t i = 0; i < q.size(); ++i) x.segment(problem_->agent_offset(static_cast<int>(i)), q[i].size()) = q[i];
  if (estimator_) x = estimator_->estimate(x, latency_s_);
  const Plan& plan = mpc_->step(x);
  const bool stopped = plan.source == policy::PlanSource::stopped;
  if (dynamic_) {  // every agent is commanded the object's acceleration
    v = x.segment<model::kPoseDim>(TeamProblem::object_velocity_offset());
    const VectorXd u = stopped ? braking(v, sampling_time_s_, input_min_, input_max_) : plan.inputs[0];
    if (estimator_) estimator_->applied(u);
    return std::vector<VectorXd>(q.size(), u);
  }
  if (estimator_) estimator_->applied(stopped ? VectorXd::Zero(model::kPoseDim) : plan.inputs[0]);
  std::vector<VectorXd> rates;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const int o = problem_->agent_offset(static_cast<int>(i)), n = static_cast<int>(q[i].size());
    const VectorXd w = stopped ? VectorXd::Zero(n) : problem_->joint_rates(static_cast<int>(i), x.segment(o, n), plan.inputs[0]);
    rates.push_back(clamp(w, rate_min_[i], rate_max_[i]));
  }
  return rates;
}

// ------------------------------------------------------------------------------------------ the team

TeamController::TeamController(const scenario::Scenario& sc) : scheme_(sc.scheme), dynamic_(sc.model == scenario::Model::dynamic) {
  for (const auto& a : sc.agents) ids_.push_back(a.id);
  if (scheme_ == scenario::Scheme::cnmpc) {
    cnmpc_ = std::make_unique<CnmpcTeam>(sc);
    return;
  }
  order_.resize(sc.agents.size());
  for (std::size_t i = 0; i < sc.agents.size(); ++i) order_[sc.agents[i].priority - 1] = static_cast<int>(i);
  for (int index : order_) agents_.push_back(std::make_unique<DnmpcAgent>(sc, index));
}

void TeamController::plan_latency(const std::vector<double>& latency_s) {
  if (latency_s.size() != ids_.size())
    throw Error("TeamController: expected a command latency per agent, got " + std::to_string(latency_s.size()));
  if (cnmpc_) {
    if (std::adjacent_find(latency_s.begin(), latency_s.end(), std::not_equal_to<>()) != latency_s.end())
      throw Error("TeamController: the CNMPC's commands go out together: one command latency for every agent");
    cnmpc_->plan_latency(latency_s.front());
  }
  for (std::size_t r = 0; r < agents_.size(); ++r) agents_[r]->plan_latency(latency_s.at(order_[r]));
}

TeamCommand TeamController::step(const std::vector<VectorXd>& q, const std::vector<VectorXd>& qd) {
  if (dynamic_ && qd.size() != q.size()) throw Error("TeamController: the dynamic model needs every agent's q and q'");
  TeamCommand cmd;
  cmd.inputs.resize(q.size());
  if (cnmpc_) {
    cmd.inputs = cnmpc_->step(q, qd);
    const Plan& plan = cnmpc_->plan();
    cmd.reports.push_back({kCnmpcName, plan.result, plan.source, cnmpc_->object_plan().object_poses});
    return cmd;
  }
  std::vector<policy::ObjectPlan> plans(q.size());  // by scenario index, filled in rank order
  std::vector<VectorXd> states(q.size());
  const policy::ObjectPlan* leader = nullptr;
  for (std::size_t r = 0; r < agents_.size(); ++r) {
    DnmpcAgent& agent = *agents_[r];
    const int index = order_[r];
    states[index] = dynamic_ ? VectorXd((VectorXd(2 * q[index].size()) << q[index], qd[index]).finished()) : q[index];
    std::vector<const policy::ObjectPlan*> higher, coupled;
    for (int j : agent.avoided_agents()) higher.push_back(&plans[j]);
    for (int j : agent.coupled_agents()) coupled.push_back(&plans[j]);
    const Plan& plan = agent.step(states[index], leader, higher, coupled);
    plans[index] = agent.object_plan();
    if (agent.is_leader()) leader = &plans[index];
    cmd.inputs[index] = agent.command(plan, agent.planned_from());
    cmd.reports.push_back({participant_name(agent.id()), plan.result, plan.source, plans[index].object_poses});
  }
  // one robot that stops holds the object still: the others must not drag it (the DDS agents do the same
  // on a Stop sample)
  const bool any_stopped = std::any_of(cmd.reports.begin(), cmd.reports.end(),
                                       [](const policy::SolveReport& r) { return r.source == policy::PlanSource::stopped; });
  if (any_stopped)
    for (std::size_t r = 0; r < agents_.size(); ++r) cmd.inputs[order_[r]] = agents_[r]->stop_input(states[order_[r]]);
  return cmd;
}

}  // namespace coop::control
