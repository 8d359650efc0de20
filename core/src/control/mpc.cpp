#include "coop/control/mpc.hpp"

#include <algorithm>

#include "coop/core/error.hpp"

namespace coop::control {

MpcController::MpcController(std::unique_ptr<ocp::StageProblem> problem, SolverSettings settings)
    : problem_(std::move(problem)),
      ipopt_(*problem_, settings.ipopt),
      kind_(settings.kind),
      time_budget_s_(settings.ipopt.max_wall_time_s),
      startup_time_budget_s_(settings.startup_time_budget_s) {
  const int n = problem_->horizon();
  if (kind_ != ocp::SolverKind::ipopt) {
    settings.sqp.mode = kind_ == ocp::SolverKind::rti ? ocp::SqpMode::real_time_iteration : ocp::SqpMode::converged;
    primary_ = std::make_unique<ocp::SqpSolver>(*problem_, settings.sqp);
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
  ipopt_.set_time_budget(seconds);
  if (primary_) primary_->set_time_budget(seconds);
}

void MpcController::set_initial_guess(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs) {
  const int n = problem_->horizon();
  if (static_cast<int>(states.size()) != n + 1 || static_cast<int>(inputs.size()) != n)
    throw Error("MpcController::set_initial_guess: expected " + std::to_string(n + 1) + " states and " +
                std::to_string(n) + " inputs");
  ipopt_.set_guess({states, inputs, {}, {}});
  started_ = true;
  guess_ready_ = true;  // the next solve starts from it, not from the last solution moved on
  primary_ready_ = false;  // the SQP's own iterate is older: Ipopt solves from the guess, then hands over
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

void MpcController::prepare() {
  if (!primary_ready_ || prepared_) return;
  primary_->shift();
  primary_->prepare();
  prepared_ = true;
}

const Plan& MpcController::step(const VectorXd& state) {
  if (state.size() != problem_->state_dim() || !state.allFinite())
    throw Error("MpcController::step: the state must have " + std::to_string(problem_->state_dim()) +
                " finite entries");
  double spent_s = 0.0;  // on a real-time solve that was then replaced
  bool budget_cut = false;  // Ipopt's budget is what the real-time solve left
  if (primary_ready_) {
    prepare();
    prepared_ = false;
    const ocp::SolveResult r = primary_->solve(state);
    if (r.usable()) {
      take_plan(primary_->solution());
      plan_.result = r;
      return plan_;
    }
    // trouble: this step is solved by Ipopt from the last good plan, moved on by one step
    spent_s = r.solve_time_s;
    primary_ready_ = false;
    ++ipopt_fallbacks_;
    last_good_ = {plan_.states, plan_.inputs, {}, {}};
    ipopt_.set_guess(last_good_);
    ipopt_.shift();
    guess_ready_ = true;
    // the fallback has what is left of the step's budget: a whole period's Ipopt solve after a failed real-time
    // step would miss the deadline. Too little left: the previous plan moved on (the thesis' candidate), and
    // Ipopt starts the next step from it
    const double left = time_budget_s_ - spent_s;
    if (left < kFallbackBudgetShare * time_budget_s_) {
      shift_plan();
      plan_.result = r;
      if (!last_good_.states.empty()) {
        last_good_ = last_good_.shifted();
        ipopt_.set_guess(last_good_.shifted());
      }
      return plan_;
    }
    ipopt_.set_time_budget(left);
    budget_cut = true;
  }
  ocp::SolveResult result = solve_with_ipopt(state);
  if (budget_cut) ipopt_.set_time_budget(time_budget_s_);
  result.solve_time_s += spent_s;
  if (primary_ && result.usable()) load_primary_from_ipopt();
  plan_.result = result;
  if (plan_.inputs.empty()) {  // nothing was ever solved: hold still
    plan_.states.assign(problem_->horizon() + 1, state);
    plan_.inputs.assign(problem_->horizon(), clamp_input(0, VectorXd::Zero(problem_->input_dim())));
    plan_.source = policy::PlanSource::stopped;
  }
  return plan_;
}

ocp::SolveResult MpcController::solve_with_ipopt(const VectorXd& state) {
  const int n = problem_->horizon();
  if (!started_) {  // the state held still
    ipopt_.set_guess({std::vector<VectorXd>(n + 1, state), std::vector<VectorXd>(n, VectorXd::Zero(problem_->input_dim())), {}, {}});
    started_ = true;
  } else if (!guess_ready_ && ipopt_.has_solution()) {
    ipopt_.shift();
  }
  guess_ready_ = false;
  // until Ipopt has solved once, the start-up budget (the cold start comes before the robots move)
  const bool longer_start = !ipopt_.has_solution() && startup_time_budget_s_ > time_budget_s_;
  if (longer_start) ipopt_.set_time_budget(startup_time_budget_s_);
  ocp::SolveResult result;
  try {
    result = ipopt_.solve(state);
  } catch (const Error&) {
    result.status = ocp::SolveStatus::failed;
  }
  if (longer_start) ipopt_.set_time_budget(time_budget_s_);
  result.solver = ocp::SolverKind::ipopt;
  const ocp::StageTrajectory& z = ipopt_.solution();
  const auto finite = [](const std::vector<VectorXd>& v) {
    return std::all_of(v.begin(), v.end(), [](const VectorXd& x) { return x.allFinite(); });
  };
  if (result.usable() && finite(z.states) && finite(z.inputs)) {
    take_plan(z);
    last_good_ = {z.states, z.inputs, {}, {}};
  } else {
    if (result.usable()) result.status = ocp::SolveStatus::failed;  // a non-finite "solution"
    shift_plan();
    // the next solve starts from the last good solution moved on by one more step, not from the failed iterate
    if (!last_good_.states.empty()) {
      last_good_ = last_good_.shifted();
      ipopt_.set_guess(last_good_.shifted());
      guess_ready_ = true;
    }
  }
  return result;
}

void MpcController::take_plan(const ocp::StageTrajectory& solution) {
  const int n = problem_->horizon();
  plan_.states.resize(n + 1);
  plan_.inputs.resize(n);
  for (int k = 0; k <= n; ++k) {
    plan_.states[k] = solution.states[k];
    if (k < n) {
      plan_.inputs[k] = solution.inputs[k];
      clamp_in_place(k, plan_.inputs[k]);
    }
  }
  plan_.source = policy::PlanSource::solved;
  plan_.shifts = 0;
}

void MpcController::load_primary_from_ipopt() {
  const ocp::StageTrajectory& z = ipopt_.solution();
  primary_->set_guess({plan_.states, plan_.inputs, z.dynamics, z.rows});
  primary_ready_ = true;
  prepared_ = false;
}

}  // namespace coop::control
