#include "coop/ocp/sqp_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "coop/core/error.hpp"

namespace coop::ocp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

OcpQpDims dims_of(const StageProblem& p) {
  OcpQpDims d{p.state_dim(), p.input_dim(), p.horizon(), {}, p.state_blocks()};
  for (int k = 0; k <= p.horizon(); ++k) d.ng.push_back(p.constraint_dim(k));
  return d;
}

/// How far g is outside [lo, hi] (0 inside).
double violation(double g, double lo, double hi) { return std::max(0.0, lo - g) + std::max(0.0, g - hi); }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

OcpQpSettings real_time_qp_settings() {
  OcpQpSettings s;
  s.start_complementarity = 1.0;
  s.start_bound_slack = 0.01;
  s.step_rule = QpStepRule::mehrotra;
  return s;
}

SqpSolver::SqpSolver(const StageProblem& problem, SqpSettings settings)
    : problem_(problem),
      settings_(settings),
      nx_(problem.state_dim()),
      nu_(problem.input_dim()),
      horizon_(problem.horizon()),
      qp_(dims_of(problem)),
      qp_solution_(dims_of(problem)),
      ipm_(dims_of(problem), settings.qp) {
  const int n = horizon_, w = nx_ + nu_;
  bounds_.resize(n + 1);
  x_lo_.resize(n + 1);
  x_hi_.resize(n + 1);
  u_lo_.resize(n);
  u_hi_.resize(n);
  x_.assign(n + 1, VectorXd::Zero(nx_));
  u_.assign(n, VectorXd::Zero(nu_));
  x_trial_ = x_;
  u_trial_ = u_;
  dyn_mult_.assign(n, VectorXd::Zero(nx_));
  row_mult_.resize(n + 1);
  values_.resize(n + 1);
  evaluated_.assign(n + 1, 0);
  hessians_.resize(n + 1);
  for (int k = 0; k <= n; ++k) {
    const int ng = problem.constraint_dim(k), cols = k < n ? w : nx_;
    bounds_[k] = problem.constraint_bounds(k);
    if (bounds_[k].lo.size() != ng || bounds_[k].hi.size() != ng || static_cast<int>(bounds_[k].soft.size()) != ng)
      throw Error("SqpSolver: constraint bounds of stage " + std::to_string(k) + " do not have " + std::to_string(ng) +
                  " rows");
    if (k == 0) {
      x_lo_[k].setConstant(nx_, -kInf);
      x_hi_[k].setConstant(nx_, kInf);
    } else {
      problem.state_bounds(k, x_lo_[k], x_hi_[k]);
    }
    if (k < n) problem.input_bounds(k, u_lo_[k], u_hi_[k]);
    row_mult_[k].setZero(ng);
    zero_rows_.push_back(VectorXd::Zero(ng));
    values_[k] = StageValues::sized(nx_, nu_, ng, k == n);
    data_.push_back(problem_.make_data(k));
    hessians_[k].setZero(cols, cols);
    for (int r = 0; r < ng; ++r) qp_.soft[k][r] = bounds_[k].soft[r] ? 1 : 0;
  }
  trial_values_ = values_;
  zero_dyn_.setZero(nx_);
  // the decompositions' storage, once (computed on identities: a copy of a size-only constructed one reads
  // an unset status)
  eigen_big_ = SymmetricEigen(w);
  eigen_terminal_ = SymmetricEigen(nx_);
  llt_big_.compute(MatrixXd::Identity(w, w));
  llt_terminal_.compute(MatrixXd::Identity(nx_, nx_));
  shifted_big_.setZero(w, w);
  shifted_terminal_.setZero(nx_, nx_);
  clipped_big_.setZero(w);
  clipped_terminal_.setZero(nx_);
  qp_.soft_penalty = problem.soft_penalty();
}

void SqpSolver::set_guess(const StageTrajectory& guess) {
  const int n = horizon_;
  const auto& states = guess.states;
  const auto& inputs = guess.inputs;
  if (static_cast<int>(states.size()) != n + 1 || static_cast<int>(inputs.size()) != n)
    throw Error("SqpSolver::set_guess: expected " + std::to_string(n + 1) + " states and " + std::to_string(n) + " inputs");
  for (int k = 0; k <= n; ++k) {
    if (states[k].size() != nx_ || (k < n && inputs[k].size() != nu_))
      throw Error("SqpSolver::set_guess: stage " + std::to_string(k) + " has the wrong size");
    x_[k] = states[k].cwiseMax(x_lo_[k]).cwiseMin(x_hi_[k]);
    if (k < n) u_[k] = inputs[k].cwiseMax(u_lo_[k]).cwiseMin(u_hi_[k]);
  }
  for (int k = 0; k < n; ++k)
    if (guess.dynamics.empty()) dyn_mult_[k].setZero();
    else if (guess.dynamics.at(k).size() == nx_) dyn_mult_[k] = guess.dynamics[k];
    else throw Error("SqpSolver::set_guess: dynamics multipliers of stage " + std::to_string(k) + " have the wrong size");
  for (int k = 0; k <= n; ++k)
    if (guess.rows.empty()) row_mult_[k].setZero();
    else if (guess.rows.at(k).size() == row_mult_[k].size()) row_mult_[k] = guess.rows[k];
    else throw Error("SqpSolver::set_guess: row multipliers of stage " + std::to_string(k) + " have the wrong size");
  prepared_ = false;
  moved_on_ = false;
  evaluated_at_iterate_ = false;
  std::fill(evaluated_.begin(), evaluated_.end(), 0);
}

void SqpSolver::shift() {
  moved_on_ = true;
  const int n = horizon_;
  for (int k = 0; k + 1 < n; ++k) {
    x_[k] = x_[k + 1];
    u_[k] = u_[k + 1];
    dyn_mult_[k] = dyn_mult_[k + 1];
  }
  x_[n - 1] = x_[n];  // the last state and input are repeated
  for (int k = 0; k < n; ++k)
    if (row_mult_[k].size() == row_mult_[k + 1].size()) row_mult_[k] = row_mult_[k + 1];
  prepared_ = false;
  // After a real-time step, the step's evaluation still holds for the terminal stage (x_N did not move) and,
  // when the stages are alike, stage k + 1's for stage k, k = 1 .. N-2 (stage N-1 has a new point, stage 0 is
  // evaluated at the state)
  std::fill(evaluated_.begin(), evaluated_.end(), 0);
  if (evaluated_at_iterate_) {
    evaluated_[n] = 1;
    if (problem_.stages_alike() && n >= 3) {
      std::rotate(values_.begin() + 1, values_.begin() + 2, values_.begin() + n);  // stage 1's to N-1 (sized alike)
      std::rotate(data_.begin() + 1, data_.begin() + 2, data_.begin() + n);
      std::fill(evaluated_.begin() + 1, evaluated_.begin() + n - 1, 1);
    }
  }
  evaluated_at_iterate_ = false;
}

void SqpSolver::evaluate_stage(int k, const std::vector<VectorXd>& x, const std::vector<VectorXd>& u,
                               std::vector<StageValues>& v) const {
  if (k < horizon_) problem_.evaluate(k, x[k], u[k], *data_[k], v[k]);
  else problem_.evaluate(horizon_, x[horizon_], u[0].head(0), *data_[horizon_], v[horizon_]);
}

void SqpSolver::evaluate_all(const std::vector<VectorXd>& x, const std::vector<VectorXd>& u,
                             std::vector<StageValues>& v) const {
  for (int k = 0; k <= horizon_; ++k) evaluate_stage(k, x, u, v);
}

void SqpSolver::prepare() {
  // the evaluation shift() kept holds while the derivative parameters are those it was made with; its value
  // parameters were the step's (of the next stage, for a stage moved on)
  const bool kept = problem_.derivative_parameter_version() == evaluated_derivatives_;
  for (int k = 1; k <= horizon_; ++k) {
    if (kept && evaluated_[k]) problem_.refresh_parameter_rows(k, x_[k], *data_[k], values_[k]);
    else evaluate_stage(k, x_, u_, values_);
    build_qp_stage(k);
  }
  std::fill(evaluated_.begin(), evaluated_.end(), 0);
  // Gauss-Newton: the blocks are convexified in any case (exact: only when the exact Hessian fails)
  if (settings_.hessian == SqpHessian::gauss_newton) set_qp_hessians(true, 1);
  prepared_values_ = problem_.value_parameter_version();
  prepared_derivatives_ = problem_.derivative_parameter_version();
  prepared_ = true;
}

void SqpSolver::set_qp_hessians(bool convexify, int first_stage, int last_stage) {
  for (int k = first_stage; k <= (last_stage < 0 ? horizon_ : last_stage); ++k) {
    qp_.H[k] = hessians_[k];
    if (convexify) regularize(k);
  }
}

namespace {

// Gershgorin: every eigenvalue of a symmetric H lies within its row's |off-diagonal| sum of a diagonal entry,
// so H - floor I is positive definite when each diagonal entry exceeds floor by more than that sum (a
// Gauss-Newton block: diagonal weights, a few small couplings), found without a factorization. H's lower
// triangle, as the Cholesky factorization reads it.
bool above_floor_by_rows(const MatrixXd& h, double floor) {
  const Eigen::Index n = h.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    double off = 0.0;
    for (Eigen::Index j = 0; j < i; ++j) off += std::abs(h(i, j));
    for (Eigen::Index j = i + 1; j < n; ++j) off += std::abs(h(j, i));
    if (!(h(i, i) - off > floor)) return false;
  }
  return true;
}

}  // namespace

void SqpSolver::regularize(int k) {
  MatrixXd& H = qp_.H[k];
  if (above_floor_by_rows(H, settings_.hessian_floor)) return;  // the Hessian as it is, as the Cholesky test below finds
  const bool terminal = k == horizon_;
  MatrixXd& shifted = terminal ? shifted_terminal_ : shifted_big_;
  auto& llt = terminal ? llt_terminal_ : llt_big_;
  shifted = H;
  shifted.diagonal().array() -= settings_.hessian_floor;
  llt.compute(shifted);
  if (llt.info() == Eigen::Success) return;  // already above the floor: the exact Hessian
  auto& eigen = terminal ? eigen_terminal_ : eigen_big_;
  VectorXd& clipped = terminal ? clipped_terminal_ : clipped_big_;
  eigen.compute(H);
  clipped = eigen.eigenvalues().cwiseMax(settings_.hessian_floor);
  shifted.noalias() = eigen.eigenvectors() * clipped.asDiagonal();
  H.noalias() = shifted * eigen.eigenvectors().transpose();
}

void SqpSolver::build_qp_stage(int k) {
  const int n = horizon_;
  const StageValues& v = values_[k];
  const auto u = k < n ? u_[k].head(nu_) : u_[0].head(0);
  const bool exact = settings_.hessian == SqpHessian::exact;
  const VectorXd& dyn_mult = exact ? dyn_mult_[std::min(k, n - 1)] : zero_dyn_;
  const auto dyn = k < n ? dyn_mult.head(nx_) : dyn_mult.head(0);
  problem_.lagrangian_hessian(k, x_[k], u, 1.0, dyn, exact ? row_mult_[k] : zero_rows_[k], *data_[k], hessians_[k]);
  qp_.h[k] = v.cost_grad;
  if (k < n) {
    qp_.A[k] = v.next_x;
    qp_.B[k] = v.next_u;
    qp_.b[k] = v.next - x_[k + 1];
    qp_.z_lo[k].tail(nu_) = u_lo_[k] - u_[k];
    qp_.z_hi[k].tail(nu_) = u_hi_[k] - u_[k];
  }
  qp_.z_lo[k].head(nx_) = x_lo_[k] - x_[k];
  qp_.z_hi[k].head(nx_) = x_hi_[k] - x_[k];
  qp_.G[k] = v.g_jac;
  qp_.g_lo[k] = bounds_[k].lo - v.g;
  qp_.g_hi[k] = bounds_[k].hi - v.g;
}

void SqpSolver::build_qp(const VectorXd& initial_state) {
  for (int k = 0; k <= horizon_; ++k) build_qp_stage(k);
  qp_.x_init = initial_state - x_[0];
}

double SqpSolver::merit(const std::vector<StageValues>& v, const std::vector<VectorXd>& x, double weight) const {
  double phi = 0.0;
  const double rho = problem_.soft_penalty();
  for (int k = 0; k <= horizon_; ++k) {
    phi += v[k].cost;
    if (k < horizon_) phi += weight * (v[k].next - x[k + 1]).lpNorm<1>();
    for (int r = 0; r < v[k].g.size(); ++r)
      phi += (bounds_[k].soft[r] ? rho : weight) * violation(v[k].g(r), bounds_[k].lo(r), bounds_[k].hi(r));
  }
  return phi;
}

double SqpSolver::merit_slope() const {
  // an upper bound of the merit function's directional derivative along the QP's step: the step satisfies the
  // linearized dynamics and hard rows, so their violation falls at the rate it has; soft rows by their linearization
  const double rho = problem_.soft_penalty();
  double slope = 0.0;
  for (int k = 0; k <= horizon_; ++k) {
    const StageValues& v = values_[k];
    slope += v.cost_grad.dot(qp_solution_.z[k]);
    if (k < horizon_) slope -= merit_weight_ * (v.next - x_[k + 1]).lpNorm<1>();
    for (int r = 0; r < v.g.size(); ++r) {
      const double now = violation(v.g(r), bounds_[k].lo(r), bounds_[k].hi(r));
      if (bounds_[k].soft[r]) {
        const double linear = violation(v.g(r) + v.g_jac.row(r).dot(qp_solution_.z[k]), bounds_[k].lo(r), bounds_[k].hi(r));
        slope += rho * (linear - now);
      } else {
        slope -= merit_weight_ * now;
      }
    }
  }
  return slope;
}

double SqpSolver::hard_violation(const std::vector<StageValues>& v, const std::vector<VectorXd>& x) const {
  double worst = 0.0;
  for (int k = 0; k <= horizon_; ++k) {
    if (k < horizon_) worst = std::max(worst, (v[k].next - x[k + 1]).lpNorm<Eigen::Infinity>());
    for (int r = 0; r < v[k].g.size(); ++r)
      if (!bounds_[k].soft[r]) worst = std::max(worst, violation(v[k].g(r), bounds_[k].lo(r), bounds_[k].hi(r)));
  }
  return worst;
}

bool SqpSolver::acceptable_plan(const std::vector<StageValues>& v, const std::vector<VectorXd>& x) const {
  for (int k = 0; k <= horizon_; ++k) {
    if (k < horizon_ && (v[k].next - x[k + 1]).lpNorm<Eigen::Infinity>() > (k == 0 ? settings_.trouble_violation : settings_.trouble_defect))
      return false;
    for (int r = 0; r < v[k].g.size(); ++r)
      if (!bounds_[k].soft[r] && violation(v[k].g(r), bounds_[k].lo(r), bounds_[k].hi(r)) > settings_.trouble_violation) return false;
  }
  return true;
}

SolveResult SqpSolver::solve(const VectorXd& initial_state) {
  const SqpMode mode = settings_.mode;
  const auto t0 = std::chrono::steady_clock::now();
  SolveResult result;
  result.solver = kind();
  result.status = SolveStatus::failed;
  if (initial_state.size() != nx_ || !initial_state.allFinite()) {
    result.solve_time_s = seconds_since(t0);
    return result;
  }
  const int n = horizon_;
  const double rho = problem_.soft_penalty();
  // the first QP: stages k >= 1 as prepared (brought up to date with parameters set since), then stage 0 at
  // the measurement (x_0 is fixed)
  if (prepared_ && problem_.derivative_parameter_version() != prepared_derivatives_) prepared_ = false;
  if (!prepared_) {
    prepare();
  } else if (problem_.value_parameter_version() != prepared_values_) {
    for (int k = 1; k <= n; ++k) {
      problem_.refresh_parameter_rows(k, x_[k], *data_[k], values_[k]);
      qp_.g_lo[k] = bounds_[k].lo - values_[k].g;
      qp_.g_hi[k] = bounds_[k].hi - values_[k].g;
    }
  }
  prepared_ = false;  // what follows moves the iterate
  evaluated_at_iterate_ = false;
  std::fill(evaluated_.begin(), evaluated_.end(), 0);
  x_[0] = initial_state;
  evaluate_stage(0, x_, u_, values_);
  build_qp_stage(0);
  qp_.x_init = initial_state - x_[0];
  qp_iterations_ = 0;
  const int max_iterations = mode == SqpMode::real_time_iteration ? 1 + settings_.rti_corrections : settings_.max_iterations;
  for (int it = 0; it < max_iterations; ++it) {
    if (it > 0) build_qp(initial_state);
    result.iterations = it + 1;
    // the exact Hessian first (Newton's quadratic convergence; the Riccati factorization fails where it is not
    // positive definite on the QP's free directions); blocks convexified when it fails or gives no descent
    bool convexified = settings_.hessian == SqpHessian::gauss_newton;
    double step = 0.0, slope = 0.0, phi0 = 0.0;
    QpStatus qs = QpStatus::numerical_failure;
    for (bool first_pass = true;; first_pass = false) {
      // a prepared Gauss-Newton QP has its stages k >= 1 convexified already
      const bool prepared_blocks = it == 0 && first_pass && settings_.hessian == SqpHessian::gauss_newton;
      if (prepared_blocks) set_qp_hessians(true, 0, 0);
      else set_qp_hessians(convexified);
      for (auto& z : qp_solution_.z) z.setZero();
      // the real-time iteration's first QP of a step: from the last step's QP moved on, as the iterate was
      const bool moved_on = settings_.warm_start_qp && mode == SqpMode::real_time_iteration && it == 0 && first_pass && moved_on_;
      qs = ipm_.solve(qp_, qp_solution_, moved_on ? QpStart::previous_moved_on : QpStart::cold);
      qp_iterations_ += qp_solution_.iterations;
      if (qs == QpStatus::solved) {
        step = 0.0;
        for (const auto& z : qp_solution_.z) step = std::max(step, z.lpNorm<Eigen::Infinity>());
        if (mode == SqpMode::real_time_iteration || !std::isfinite(step)) break;
        // the exact L1 merit function with a weight above the multipliers of the hard rows and the dynamics
        double largest = 0.0;
        for (int k = 0; k <= n; ++k) {
          if (k > 0) largest = std::max(largest, qp_solution_.pi[k].lpNorm<Eigen::Infinity>());
          for (int r = 0; r < qp_solution_.g_mult[k].size(); ++r)
            if (!bounds_[k].soft[r]) largest = std::max(largest, std::abs(qp_solution_.g_mult[k](r)));
        }
        merit_weight_ = std::max(merit_weight_, 1.1 * largest + 1e-3);
        phi0 = merit(values_, x_, merit_weight_);
        slope = merit_slope();
        if (slope < 0.0 || step <= settings_.step_tolerance) break;
      }
      if (convexified) break;
      convexified = true;  // no solution or no descent with the exact Hessian: once more, convexified
    }
    if (qs != QpStatus::solved) {
      result.status = SolveStatus::infeasible;
      result.trouble = "the QP was not solved (" + to_string(qs) + "; " + qp_solution_.residuals.to_string() + ")";
      break;
    }
    if (!std::isfinite(step)) break;

    double alpha = 1.0;
    if (mode == SqpMode::converged) {
      const bool feasible = hard_violation(values_, x_) <= settings_.feasibility_tolerance;
      if (step <= settings_.step_tolerance && feasible) {
        result.status = SolveStatus::solved;
        break;
      }
      // a step this small that the merit function cannot tell from rounding: as close as double gets
      const SolveStatus at_rounding =
          step <= 1e3 * settings_.step_tolerance && feasible ? SolveStatus::acceptable : SolveStatus::failed;
      // the convexified QP always gives descent, but for rounding at a tiny step; and a descent the merit
      // function cannot resolve (below one ulp of it: seen on aarch64, whose fused multiply-adds round
      // otherwise) leaves the line search accepting steps by chance, for ever
      if (slope >= 0.0 || -slope <= std::numeric_limits<double>::epsilon() * std::abs(phi0)) {
        result.status = at_rounding;
        break;
      }
      bool accepted = false;
      for (int trial = 0; trial < 30 && !accepted; ++trial, alpha *= 0.5) {
        for (int k = 0; k <= n; ++k) {
          x_trial_[k] = x_[k] + alpha * qp_solution_.z[k].head(nx_);
          if (k < n) u_trial_[k] = u_[k] + alpha * qp_solution_.z[k].tail(nu_);
        }
        evaluate_all(x_trial_, u_trial_, trial_values_);
        accepted = merit(trial_values_, x_trial_, merit_weight_) <= phi0 + 1e-4 * alpha * slope;
        if (accepted) break;
      }
      if (!accepted) {
        result.status = at_rounding;
        break;
      }
      std::swap(x_, x_trial_);
      std::swap(u_, u_trial_);
      std::swap(values_, trial_values_);
    } else {
      for (int k = 0; k <= n; ++k) {
        x_[k] += qp_solution_.z[k].head(nx_);
        if (k < n) u_[k] += qp_solution_.z[k].tail(nu_);
      }
      evaluate_all(x_, u_, values_);
      evaluated_at_iterate_ = true;
      evaluated_derivatives_ = problem_.derivative_parameter_version();
    }
    for (int k = 0; k <= n; ++k) {
      if (k < n) dyn_mult_[k] += alpha * (qp_solution_.pi[k + 1] - dyn_mult_[k]);
      row_mult_[k] += alpha * (qp_solution_.g_mult[k] - row_mult_[k]);
    }
    if (mode == SqpMode::real_time_iteration) {
      result.status = acceptable_plan(values_, x_) ? SolveStatus::solved : SolveStatus::failed;
      if (result.usable()) break;
      if (it + 1 < max_iterations) continue;  // a correction: one more full Newton step from here, linearized anew
      result.trouble = "the step breaks hard rows or the dynamics by " + std::to_string(hard_violation(values_, x_)) + " after " +
                       std::to_string(it + 1) + " iterations";
      break;
    }
    if (alpha == 1.0 && step <= settings_.step_tolerance && hard_violation(values_, x_) <= settings_.feasibility_tolerance) {
      result.status = SolveStatus::solved;
      break;
    }
    if (seconds_since(t0) > settings_.max_wall_time_s) {
      result.status = SolveStatus::time_limit;
      break;
    }
    result.status = SolveStatus::iteration_limit;
  }
  result.objective = 0.0;
  result.max_slack = 0.0;
  for (int k = 0; k <= n; ++k) {
    result.objective += values_[k].cost;
    for (int r = 0; r < values_[k].g.size(); ++r)
      if (bounds_[k].soft[r]) {
        const double v = violation(values_[k].g(r), bounds_[k].lo(r), bounds_[k].hi(r));
        result.objective += rho * v;
        result.max_slack = std::max(result.max_slack, v);
      }
  }
  if (result.usable()) has_solution_ = true;
  result.qp_iterations = qp_iterations_;
  result.solve_time_s = seconds_since(t0);
  return result;
}

}  // namespace coop::ocp
