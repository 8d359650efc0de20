#include "coop/control/mpc.hpp"

#include <algorithm>

#include "coop/core/error.hpp"

namespace coop::control {

MpcController::MpcController(std::unique_ptr<ocp::StageProblem> problem, SolverSettings settings)
    : problem_(std::move(problem)),
      nlp_(*problem_),
      solver_(nlp_, settings.ipopt),
      kind_(settings.kind),
      time_budget_s_(settings.ipopt.max_wall_time_s),
      startup_time_budget_s_(settings.startup_time_budget_s) {
  const int n = problem_->horizon();
  if (kind_ != ocp::SolverKind::ipopt) {
    sqp_ = std::make_unique<ocp::SqpSolver>(*problem_, settings.sqp);
    dyn_mult_.assign(n, VectorXd::Zero(problem_->state_dim()));
    for (int k = 0; k <= n; ++k) row_mult_.push_back(VectorXd::Zero(problem_->constraint_dim(k)));
  }
  u_lo_.resize(n);
  u_hi_.resize(n);
  for (int k = 0; k < n; ++k) problem_->input_bounds(k, u_lo_[k], u_hi_[k]);
}

MpcController::MpcController(std::unique_ptr<ocp::StageProblem> problem, ocp::IpoptSettings settings)
    : MpcController(std::move(problem), SolverSettings{ocp::SolverKind::ipopt, std::move(settings), {}}) {}

MpcController::~MpcController() = default;

void MpcController::set_time_budget(double seconds) {
  time_budget_s_ = seconds;
  solver_.set_time_budget(seconds);
  if (sqp_) sqp_->set_time_budget(seconds);
}

void MpcController::set_initial_guess(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs) {
  const int n = problem_->horizon();
  if (static_cast<int>(states.size()) != n + 1 || static_cast<int>(inputs.size()) != n)
    throw Error("MpcController::set_initial_guess: expected " + std::to_string(n + 1) + " states and " +
                std::to_string(n) + " inputs");
  solver_.set_guess(nlp_.join(states, inputs));
  started_ = true;
}

VectorXd MpcController::clamp_input(int stage, const VectorXd& u) const {
  VectorXd out = u;
  clamp_in_place(stage, out);
  return out;
}

void MpcController::clamp_in_place(int stage, VectorXd& u) const {
  for (int i = 0; i < u.size(); ++i) {
    if (!std::isfinite(u(i))) u(i) = 0.0;
    u(i) = std::clamp(u(i), u_lo_[stage](i), u_hi_[stage](i));
  }
}

void MpcController::shift_plan() {
  if (plan_.inputs.empty() || plan_.source == policy::PlanSource::stopped) {
    plan_.source = policy::PlanSource::stopped;
    return;
  }
  ++plan_.shifts;
  if (plan_.shifts >= problem_->horizon()) {
    plan_.source = policy::PlanSource::stopped;
    for (auto& u : plan_.inputs) u = clamp_input(0, VectorXd::Zero(problem_->input_dim()));
    return;
  }
  plan_.states.erase(plan_.states.begin());
  plan_.states.push_back(plan_.states.back());
  plan_.inputs.erase(plan_.inputs.begin());
  plan_.inputs.push_back(clamp_input(problem_->horizon() - 1, VectorXd::Zero(problem_->input_dim())));
  plan_.source = policy::PlanSource::fallback;
}

const Plan& MpcController::step(const VectorXd& state) {
  if (state.size() != problem_->state_dim() || !state.allFinite())
    throw Error("MpcController::step: the state must have " + std::to_string(problem_->state_dim()) +
                " finite entries");
  double spent_s = 0.0;  // on a real-time solve that was then replaced
  if (sqp_ready_) {
    sqp_->shift();
    ocp::SolveResult r = sqp_->solve(state, kind_ == ocp::SolverKind::rti ? ocp::SqpMode::real_time_iteration
                                                                           : ocp::SqpMode::converged);
    r.solver = kind_;
    if (r.usable()) {
      take_sqp_plan();
      plan_.result = r;
      return plan_;
    }
    // trouble: this step is solved by Ipopt from the last good plan, moved on by one step
    spent_s = r.solve_time_s;
    sqp_ready_ = false;
    ++ipopt_fallbacks_;
    last_good_ = nlp_.join(plan_.states, plan_.inputs);
    solver_.set_guess(nlp_.shift_primal(last_good_));
    guess_ready_ = true;
  }
  ocp::SolveResult result = solve_with_ipopt(state);
  result.solve_time_s += spent_s;
  if (sqp_ && result.usable()) load_sqp_from_ipopt();
  plan_.result = result;
  if (plan_.inputs.empty()) {  // nothing was ever solved: hold still
    plan_.states.assign(problem_->horizon() + 1, state);
    plan_.inputs.assign(problem_->horizon(), clamp_input(0, VectorXd::Zero(problem_->input_dim())));
    plan_.source = policy::PlanSource::stopped;
  }
  return plan_;
}

ocp::SolveResult MpcController::solve_with_ipopt(const VectorXd& state) {
  if (!started_) {
    VectorXd z = VectorXd::Zero(nlp_.num_variables());
    for (int k = 0; k <= problem_->horizon(); ++k) z.segment(nlp_.state_offset(k), state.size()) = state;
    solver_.set_guess(z);
    started_ = true;
  } else if (!guess_ready_ && solver_.has_solution()) {
    solver_.shift();
  }
  guess_ready_ = false;
  // until Ipopt has solved once, the start-up budget (the cold start comes before the robots move)
  const bool longer_start = !solver_.has_solution() && startup_time_budget_s_ > time_budget_s_;
  if (longer_start) solver_.set_time_budget(startup_time_budget_s_);
  ocp::SolveResult result;
  try {
    result = solver_.solve(state);
  } catch (const Error&) {
    result.status = ocp::SolveStatus::failed;
  }
  if (longer_start) solver_.set_time_budget(time_budget_s_);
  result.solver = ocp::SolverKind::ipopt;
  const VectorXd& z = solver_.solution();
  if (result.usable() && z.allFinite()) {
    nlp_.split(z, plan_.states, plan_.inputs);
    for (int k = 0; k < problem_->horizon(); ++k) clamp_in_place(k, plan_.inputs[k]);
    plan_.source = policy::PlanSource::solved;
    plan_.shifts = 0;
    last_good_ = z;
  } else {
    if (result.usable()) result.status = ocp::SolveStatus::failed;  // a non-finite "solution"
    shift_plan();
    // the next solve starts from the last good solution moved on by one more step, not from the failed iterate
    if (last_good_.size() == nlp_.num_variables()) {
      last_good_ = nlp_.shift_primal(last_good_);
      solver_.set_guess(nlp_.shift_primal(last_good_));
      guess_ready_ = true;
    }
  }
  return result;
}

void MpcController::take_sqp_plan() {
  const int n = problem_->horizon();
  plan_.states.resize(n + 1);
  plan_.inputs.resize(n);
  for (int k = 0; k <= n; ++k) {
    plan_.states[k] = sqp_->states()[k];
    if (k < n) {
      plan_.inputs[k] = sqp_->inputs()[k];
      clamp_in_place(k, plan_.inputs[k]);
    }
  }
  plan_.source = policy::PlanSource::solved;
  plan_.shifts = 0;
}

void MpcController::load_sqp_from_ipopt() {
  const VectorXd& lambda = solver_.constraint_multipliers();
  for (int k = 0; k <= problem_->horizon(); ++k) {
    if (k < problem_->horizon()) dyn_mult_[k] = lambda.segment(nlp_.dynamics_row(k), problem_->state_dim());
    row_mult_[k] = lambda.segment(nlp_.path_row(k), row_mult_[k].size());
  }
  sqp_->set_guess(plan_.states, plan_.inputs, dyn_mult_, row_mult_);
  sqp_ready_ = true;
}

}  // namespace coop::control
