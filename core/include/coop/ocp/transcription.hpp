#pragma once
// Multiple-shooting transcription of a StageProblem into one sparse NLP (solver-agnostic).
//
// Decision vector (nx states, nu inputs, N stages, S soft rows):
//   z = [ x_0, u_0 | x_1, u_1 | ... | x_{N-1}, u_{N-1} | x_N | s+_1, s-_1, ..., s+_S, s-_S ]
// Constraint vector:
//   c = [ d_0; g_0 | d_1; g_1 | ... | d_{N-1}; g_{N-1} | g_N ],   d_k = F_k(x_k, u_k) - x_{k+1} = 0
//   with a soft row r of g_k relaxed as  g_lo <= g_k,r + s+_r - s-_r <= g_hi,  s+_r, s-_r >= 0
// Objective:
//   f(z) = sum_k l_k(x_k, u_k) + l_N(x_N) + rho * sum_r (s+_r + s-_r)     (exact L1 penalty)
// x_0 is fixed by its bounds to the measured state.
//
// Sparsity is frozen at construction: the Jacobian holds, per stage, the dense blocks dF/dx, dF/du, the -I of
// x_{k+1} and dg/d[x; u]; the Hessian of the Lagrangian holds the lower triangle of each stage's dense
// (nx + nu) block and of the terminal nx block. Values are written into these fixed slots, zeros included.
#include <vector>

#include "coop/ocp/stage_problem.hpp"

namespace coop::ocp {

class MultipleShootingNlp {
 public:
  explicit MultipleShootingNlp(const StageProblem& problem);

  const StageProblem& problem() const { return problem_; }
  int num_variables() const { return num_variables_; }
  int num_constraints() const { return num_constraints_; }
  int jacobian_nonzeros() const { return static_cast<int>(jac_rows_.size()); }
  int hessian_nonzeros() const { return static_cast<int>(hess_rows_.size()); }
  int state_offset(int stage) const { return stage * (nx_ + nu_); }
  int input_offset(int stage) const { return stage * (nx_ + nu_) + nx_; }
  int num_soft_rows() const { return static_cast<int>(soft_rows_.size()); }
  /// First row of d_k = F_k - x_{k+1} (k < N) and of g_k in the constraint vector.
  int dynamics_row(int stage) const { return con_offset_[stage]; }
  int path_row(int stage) const { return con_offset_[stage] + (stage < horizon_ ? nx_ : 0); }

  /// Bounds of z (x_0 fixed to `initial_state`) and of c.
  void bounds(const VectorXd& initial_state, VectorXd& z_lo, VectorXd& z_hi, VectorXd& c_lo, VectorXd& c_hi) const;
  const std::vector<int>& jacobian_rows() const { return jac_rows_; }
  const std::vector<int>& jacobian_cols() const { return jac_cols_; }
  const std::vector<int>& hessian_rows() const { return hess_rows_; }  ///< lower triangle: row >= col
  const std::vector<int>& hessian_cols() const { return hess_cols_; }

  /// Evaluation; values and first derivatives are cached for the last z.
  double objective(const double* z);
  void objective_gradient(const double* z, double* grad);
  void constraints(const double* z, double* c);
  void jacobian_values(const double* z, double* values);
  void hessian_values(const double* z, double objective_weight, const double* multipliers, double* values);

  /// z with every stage moved one step earlier and the last stage repeated (the warm start of the next
  /// sample); the same for the constraint multipliers. Bound multipliers live in z's space: shift_primal.
  VectorXd shift_primal(const VectorXd& z) const;
  VectorXd shift_constraint_multipliers(const VectorXd& lambda) const;
  /// The largest slack (0 without soft rows): how far a soft constraint is violated.
  double max_slack(const VectorXd& z) const;

  /// States x_0..x_N and inputs u_0..u_{N-1} of z.
  void split(const VectorXd& z, std::vector<VectorXd>& states, std::vector<VectorXd>& inputs) const;
  /// The inverse of split: z of states x_0..x_N and inputs u_0..u_{N-1}, every slack zero.
  VectorXd join(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs) const;

 private:
  void evaluate_at(const double* z);
  int constraint_offset(int stage) const { return con_offset_[stage]; }

  const StageProblem& problem_;
  int nx_, nu_, horizon_;
  int num_variables_ = 0, num_constraints_ = 0, slack_offset_ = 0;
  std::vector<int> con_offset_;                     // first row of d_k (k < N) or g_N (k = N)
  std::vector<std::vector<int>> soft_index_;        // per stage, per row: slack pair index or -1
  std::vector<std::pair<int, int>> soft_rows_;      // (stage, row)
  std::vector<ConstraintBounds> con_bounds_;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  std::vector<StageValues> values_;
  std::vector<std::unique_ptr<StageData>> data_;  // the problem's per-stage data, owned here
  std::vector<MatrixXd> hess_blocks_;
  VectorXd cached_z_;
  bool cache_valid_ = false;
};

}  // namespace coop::ocp
