#include "coop/control/mpc.hpp"

#include <algorithm>

#include "coop/core/error.hpp"

namespace coop::control {

std::string to_string(PlanSource s) {
  switch (s) {
    case PlanSource::solved: return "solved";
    case PlanSource::fallback: return "fallback";
    case PlanSource::stopped: return "stopped";
  }
  return "stopped";
}

MpcController::MpcController(std::unique_ptr<ocp::StageProblem> problem, ocp::IpoptSettings settings)
    : problem_(std::move(problem)), nlp_(*problem_), solver_(nlp_, std::move(settings)) {}

MpcController::~MpcController() = default;

void MpcController::set_time_budget(double seconds) { solver_.set_time_budget(seconds); }

void MpcController::set_initial_guess(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs) {
  const int n = problem_->horizon();
  if (static_cast<int>(states.size()) != n + 1 || static_cast<int>(inputs.size()) != n)
    throw Error("MpcController::set_initial_guess: expected " + std::to_string(n + 1) + " states and " +
                std::to_string(n) + " inputs");
  VectorXd z = VectorXd::Zero(nlp_.num_variables());
  for (int k = 0; k <= n; ++k) {
    z.segment(nlp_.state_offset(k), problem_->state_dim()) = states[k];
    if (k < n) z.segment(nlp_.input_offset(k), problem_->input_dim()) = inputs[k];
  }
  solver_.set_guess(z);
  started_ = true;
}

VectorXd MpcController::clamp_input(int stage, const VectorXd& u) const {
  VectorXd lo, hi;
  problem_->input_bounds(stage, lo, hi);
  VectorXd out = u;
  for (int i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out(i))) out(i) = 0.0;
    out(i) = std::clamp(out(i), lo(i), hi(i));
  }
  return out;
}

void MpcController::shift_plan() {
  if (plan_.inputs.empty() || plan_.source == PlanSource::stopped) {
    plan_.source = PlanSource::stopped;
    return;
  }
  ++plan_.shifts;
  if (plan_.shifts >= problem_->horizon()) {
    plan_.source = PlanSource::stopped;
    for (auto& u : plan_.inputs) u = clamp_input(0, VectorXd::Zero(problem_->input_dim()));
    return;
  }
  plan_.states.erase(plan_.states.begin());
  plan_.states.push_back(plan_.states.back());
  plan_.inputs.erase(plan_.inputs.begin());
  plan_.inputs.push_back(clamp_input(problem_->horizon() - 1, VectorXd::Zero(problem_->input_dim())));
  plan_.source = PlanSource::fallback;
}

const Plan& MpcController::step(const VectorXd& state) {
  if (state.size() != problem_->state_dim() || !state.allFinite())
    throw Error("MpcController::step: the state must have " + std::to_string(problem_->state_dim()) +
                " finite entries");
  if (!started_) {
    VectorXd z = VectorXd::Zero(nlp_.num_variables());
    for (int k = 0; k <= problem_->horizon(); ++k) z.segment(nlp_.state_offset(k), state.size()) = state;
    solver_.set_guess(z);
    started_ = true;
  } else if (!guess_ready_ && solver_.has_solution()) {
    solver_.shift();
  }
  guess_ready_ = false;
  ocp::SolveResult result;
  try {
    result = solver_.solve(state);
  } catch (const Error&) {
    result.status = ocp::SolveStatus::failed;
  }
  const VectorXd& z = solver_.solution();
  if (result.usable() && z.allFinite()) {
    nlp_.split(z, plan_.states, plan_.inputs);
    for (int k = 0; k < problem_->horizon(); ++k) plan_.inputs[k] = clamp_input(k, plan_.inputs[k]);
    plan_.source = PlanSource::solved;
    plan_.shifts = 0;
    last_good_ = z;
  } else {
    shift_plan();
    // the next solve starts from the last good solution moved on by one more step, not from the failed iterate
    if (last_good_.size() == nlp_.num_variables()) {
      last_good_ = nlp_.shift_primal(last_good_);
      solver_.set_guess(nlp_.shift_primal(last_good_));
      guess_ready_ = true;
    }
  }
  plan_.result = result;
  if (plan_.inputs.empty()) {  // nothing was ever solved: hold still
    plan_.states.assign(problem_->horizon() + 1, state);
    plan_.inputs.assign(problem_->horizon(), clamp_input(0, VectorXd::Zero(problem_->input_dim())));
    plan_.source = PlanSource::stopped;
  }
  return plan_;
}

}  // namespace coop::control
