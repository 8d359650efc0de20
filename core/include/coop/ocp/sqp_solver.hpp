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
#include "coop/ocp/ocp_solver.hpp"
#include "coop/ocp/solve_result.hpp"
#include "coop/ocp/stage_problem.hpp"
#include "coop/ocp/symmetric_eigen.hpp"

namespace coop::ocp {

enum class SqpMode { real_time_iteration, converged };

/// The QP's Hessian: the exact Hessian of the Lagrangian, or Gauss-Newton (the cost's alone: the problem is
/// asked with zero multipliers, which lets it skip the second derivatives of dynamics and rows).
enum class SqpHessian { exact, gauss_newton };

struct SqpSettings {
  SqpMode mode = SqpMode::converged;
  int max_iterations = 50;            ///< converged mode
  double step_tolerance = 1e-9;       ///< converged: inf-norm of the last full step
  double feasibility_tolerance = 1e-8;
  /// A plan breaking a hard row (any stage) or the first stage's dynamics (where the applied input leads) by
  /// more is trouble (units of the rows)
  double trouble_violation = kHardRowTolerance;
  /// ... or the dynamics of a later stage by more: the prediction's consistency, which moves no robot
  double trouble_defect = 1e-4;
  /// Real-time iteration: full Newton steps after the first while its plan is trouble, before the step is
  /// trouble (and the controller's Ipopt solves it); each costs one linearization and one QP.
  int rti_corrections = 2;
  double hessian_floor = 1e-6;        ///< smallest eigenvalue of a stage's Hessian block in the QP
  /// Real-time iteration: a step's first QP starts from the last step's QP moved on (QpStart::
  /// previous_moved_on: its multipliers) instead of cold. On for the DNMPC agents (control::solver_settings:
  /// 5.2.2's QPs 5.3 -> 3.5 iterations), off for the CNMPC, whose QPs it does not help (docs/ocp.md).
  bool warm_start_qp = false;
  double max_wall_time_s = 1.0;       ///< converged mode: budget of one solve
  SqpHessian hessian = SqpHessian::exact;
  OcpQpSettings qp;
};

/// The QP settings of a real-time iteration: the default tolerances (1e-10), from the central path (lambda =
/// 1 / t for the hard rows; the bounds' slacks from 0.01) with Mehrotra's step length (a failed solve made
/// once more with the fixed fraction to the boundary): 5.3 -> 3.0 interior-point iterations a step on 5.2.1,
/// 6.3 -> 5.3 on 5.2.2, no step more handed to Ipopt (docs/ocp.md).
OcpQpSettings real_time_qp_settings();

class SqpSolver : public OcpSolver {
 public:
  SqpSolver(const StageProblem& problem, SqpSettings settings = {});

  SolverKind kind() const override {
    return settings_.mode == SqpMode::real_time_iteration ? SolverKind::rti : SolverKind::sqp;
  }
  /// States and inputs are clipped into their bounds; empty multipliers are zero.
  void set_guess(const StageTrajectory& guess) override;
  /// Moves the iterate and its multipliers one stage earlier, the last stage repeated (the next warm start);
  /// after a real-time step the step's evaluation of the terminal stage is kept, and of a problem whose stages
  /// are alike (StageProblem::stages_alike) the other stages' moved with them.
  void shift() override;
  /// Linearizes the stages k >= 1 at the iterate (the first QP's data but stage 0's): what needs no state.
  /// Stages whose evaluation shift() kept are not evaluated again (their parameter rows refreshed).
  void prepare() override;
  /// One solve (one QP in RTI mode) from the iterate with x_0 = initial_state. solved / acceptable: usable.
  /// On trouble, result.trouble says what (with the QP's residuals when the QP failed).
  SolveResult solve(const VectorXd& initial_state) override;
  const StageTrajectory& solution() const override { return it_; }
  bool has_solution() const override { return has_solution_; }
  /// Wall-clock budget of a converged solve (s).
  void set_time_budget(double seconds) override { settings_.max_wall_time_s = seconds; }

  int last_qp_iterations() const { return qp_iterations_; }
  /// The QP of the last solve's last iteration, as the interior-point method got it (bench/bench_qp.cpp).
  const OcpQp& last_qp() const { return qp_; }
  const QpResiduals& last_qp_residuals() const { return qp_solution_.residuals; }

 private:
  void evaluate_all(const std::vector<VectorXd>& x, const std::vector<VectorXd>& u, std::vector<StageValues>& v) const;
  void evaluate_stage(int k, const std::vector<VectorXd>& x, const std::vector<VectorXd>& u, std::vector<StageValues>& v) const;
  void build_qp(const VectorXd& initial_state);
  void build_qp_stage(int k);
  void regularize(int stage);
  // qp_.H of stages first..last (-1: N) from hessians_, each block's eigenvalues raised to the floor
  void set_qp_hessians(bool convexify, int first_stage = 0, int last_stage = -1);
  double merit(const std::vector<StageValues>& v, const std::vector<VectorXd>& x, double weight) const;
  double merit_slope() const;
  double hard_violation(const std::vector<StageValues>& v, const std::vector<VectorXd>& x) const;
  /// The RTI's acceptance: the hard rows and the first stage's dynamics within trouble_violation, the later
  /// stages' dynamics within trouble_defect.
  bool acceptable_plan(const std::vector<StageValues>& v, const std::vector<VectorXd>& x) const;

  const StageProblem& problem_;
  SqpSettings settings_;
  int nx_, nu_, horizon_;
  std::vector<ConstraintBounds> bounds_;
  std::vector<VectorXd> x_lo_, x_hi_, u_lo_, u_hi_;
  StageTrajectory it_;  // the iterate: states, inputs, and multipliers
  std::vector<VectorXd>& x_ = it_.states;
  std::vector<VectorXd>& u_ = it_.inputs;
  std::vector<VectorXd>& dyn_mult_ = it_.dynamics;
  std::vector<VectorXd>& row_mult_ = it_.rows;
  std::vector<VectorXd> x_trial_, u_trial_;
  std::vector<VectorXd> zero_rows_;  // zero multipliers, for Gauss-Newton
  VectorXd zero_dyn_;
  std::vector<StageValues> values_, trial_values_;
  std::vector<std::unique_ptr<StageData>> data_;  // the problem's per-stage data (iterate and trial alike)
  std::vector<MatrixXd> hessians_;
  SymmetricEigen eigen_big_, eigen_terminal_;  // allocation-free (Eigen's solver allocates per compute)
  Eigen::LLT<MatrixXd> llt_big_, llt_terminal_;
  MatrixXd shifted_big_, shifted_terminal_;
  VectorXd clipped_big_, clipped_terminal_;
  OcpQp qp_;
  OcpQpSolution qp_solution_;
  RiccatiIpm ipm_;
  double merit_weight_ = 0.0;
  int qp_iterations_ = 0;
  bool has_solution_ = false;
  bool prepared_ = false;                       // stages k >= 1 of the first QP are built
  bool moved_on_ = false;                       // shift() since set_guess(): the last QP moved on warm-starts
  // values_ (and data_) are the evaluation of every stage at the iterate, since the last real-time step
  bool evaluated_at_iterate_ = false;
  unsigned long evaluated_derivatives_ = 0;     // the problem's derivative-parameter version then
  std::vector<char> evaluated_;                 // per stage: values_ kept from the last step by shift()
  unsigned long prepared_values_ = 0, prepared_derivatives_ = 0;  // the problem's parameter versions then
};

}  // namespace coop::ocp
