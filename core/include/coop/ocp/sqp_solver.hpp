#pragma once
// Sequential quadratic programming on a StageProblem, exploiting its stage structure (docs/ocp.md):
// each iteration linearizes the dynamics and the constraints stage by stage, takes the exact Hessian of the
// Lagrangian per stage (eigenvalues below a floor raised to it, so that the QP is convex), and solves the
// OcpQp with the Riccati interior-point method. Two modes:
//   - real-time iteration (RTI, as acados): one QP from the previous solution shifted, full step;
//   - converged SQP: iterate to tolerance with a backtracking line search on the exact L1 merit function.
// Soft rows are the QP's elastic rows (the same exact L1 penalty as the Ipopt transcription), so both solve
// the same problem. Trouble (QP not solved, no descent, a plan that breaks the hard rows or the dynamics by
// more than the tolerance) is reported, never hidden; the caller falls back to Ipopt.
//
// All memory is allocated by the constructor; solve() and shift() allocate nothing.
#include <Eigen/Eigenvalues>
#include <vector>

#include "coop/ocp/ocp_qp.hpp"
#include "coop/ocp/solve_result.hpp"
#include "coop/ocp/stage_problem.hpp"

namespace coop::ocp {

enum class SqpMode { real_time_iteration, converged };

/// The QP's Hessian: the exact Hessian of the Lagrangian, or Gauss-Newton (the cost's alone: the problem is
/// asked with zero multipliers, which lets it skip the second derivatives of dynamics and rows).
enum class SqpHessian { exact, gauss_newton };

struct SqpSettings {
  int max_iterations = 50;            ///< converged mode
  double step_tolerance = 1e-9;       ///< converged: inf-norm of the last full step
  double feasibility_tolerance = 1e-8;
  double trouble_violation = 1e-4;    ///< a plan breaking hard rows / dynamics by more is trouble (units of the rows)
  double hessian_floor = 1e-6;        ///< smallest eigenvalue of a stage's Hessian block in the QP
  double max_wall_time_s = 1.0;       ///< converged mode: budget of one solve
  SqpHessian hessian = SqpHessian::exact;
  OcpQpSettings qp;
};

class SqpSolver {
 public:
  SqpSolver(const StageProblem& problem, SqpSettings settings = {});

  /// Starts from states x_0..x_N and inputs u_0..u_{N-1} (clipped into their bounds) with the given
  /// multipliers: dynamics (N x nx, of x_{k+1} = F_k) and path rows (ng_k per stage, k = 0..N), in the
  /// Lagrangian's sign f + mult' c (Ipopt's). Empty multipliers mean zero.
  void set_guess(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs,
                 const std::vector<VectorXd>& dynamics_mult = {}, const std::vector<VectorXd>& row_mult = {});
  /// One solve from the stored iterate with x_0 = initial_state. solved / acceptable: a usable plan.
  SolveResult solve(const VectorXd& initial_state, SqpMode mode);
  /// Moves the iterate and its multipliers one stage earlier, the last stage repeated (the next warm start).
  void shift();
  /// Wall-clock budget of a converged solve (s).
  void set_time_budget(double seconds) { settings_.max_wall_time_s = seconds; }

  const std::vector<VectorXd>& states() const { return x_; }
  const std::vector<VectorXd>& inputs() const { return u_; }
  const std::vector<VectorXd>& dynamics_multipliers() const { return dyn_mult_; }
  const std::vector<VectorXd>& row_multipliers() const { return row_mult_; }
  int last_qp_iterations() const { return qp_iterations_; }

 private:
  void evaluate_all(const std::vector<VectorXd>& x, const std::vector<VectorXd>& u, std::vector<StageValues>& v) const;
  void build_qp(const VectorXd& initial_state);
  void regularize(int stage);
  void set_qp_hessians(bool convexify);  // qp_.H from hessians_, each block's eigenvalues raised to the floor
  double merit(const std::vector<StageValues>& v, const std::vector<VectorXd>& x, double weight) const;
  double merit_slope() const;
  double hard_violation(const std::vector<StageValues>& v, const std::vector<VectorXd>& x) const;

  const StageProblem& problem_;
  SqpSettings settings_;
  int nx_, nu_, horizon_;
  std::vector<ConstraintBounds> bounds_;
  std::vector<VectorXd> x_lo_, x_hi_, u_lo_, u_hi_;
  std::vector<VectorXd> x_, u_, dyn_mult_, row_mult_;  // iterate
  std::vector<VectorXd> x_trial_, u_trial_;
  std::vector<VectorXd> zero_rows_;  // zero multipliers, for Gauss-Newton
  VectorXd zero_dyn_;
  std::vector<StageValues> values_, trial_values_;
  std::vector<std::unique_ptr<StageData>> data_;  // the problem's per-stage data (iterate and trial alike)
  std::vector<MatrixXd> hessians_;
  Eigen::SelfAdjointEigenSolver<MatrixXd> eigen_big_, eigen_terminal_;
  Eigen::LLT<MatrixXd> llt_big_, llt_terminal_;
  MatrixXd shifted_big_, shifted_terminal_;
  VectorXd clipped_big_, clipped_terminal_;
  OcpQp qp_;
  OcpQpSolution qp_solution_;
  RiccatiIpm ipm_;
  double merit_weight_ = 0.0;
  int qp_iterations_ = 0;
};

}  // namespace coop::ocp
