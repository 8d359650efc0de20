#pragma once
// A finite-horizon optimal control problem described stage by stage, with no solver in it.
//
//   minimize    sum_{k=0}^{N-1} l_k(x_k, u_k) + l_N(x_N)
//   subject to  x_{k+1} = F_k(x_k, u_k)                       k = 0 .. N-1   (discrete dynamics)
//               g_lo_k <= g_k(x_k, u_k) <= g_hi_k              k = 0 .. N-1   (path constraints)
//               g_lo_N <= g_N(x_N) <= g_hi_N                                  (terminal constraints)
//               x_lo_k <= x_k <= x_hi_k,  u_lo_k <= u_k <= u_hi_k             (bounds; x_0 fixed to the measured state)
//
// A constraint row may be soft: it is then relaxed by an exact L1 penalty (transcription.hpp).
// Each stage knows only (x_k, u_k); the transcription places its local blocks in the global NLP.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <vector>

namespace coop::ocp {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using ConstVec = Eigen::Ref<const Eigen::VectorXd>;

/// Values and first derivatives of one stage at one point. Sizes are fixed by the problem's dimensions;
/// the transcription preallocates one per stage.
struct StageValues {
  VectorXd next;       ///< F_k(x, u), nx (unused at the terminal stage)
  MatrixXd next_x;     ///< dF/dx, nx x nx
  MatrixXd next_u;     ///< dF/du, nx x nu
  double cost = 0.0;   ///< l_k
  VectorXd cost_grad;  ///< d l_k / d[x; u], nx + nu (terminal: nx)
  VectorXd g;          ///< g_k, ng_k
  MatrixXd g_jac;      ///< d g_k / d[x; u], ng_k x (nx + nu) (terminal: ng_N x nx)

  /// Zeros of stage k's sizes (`terminal`: no input columns): what a solver preallocates per stage.
  static StageValues sized(int nx, int nu, int ng, bool terminal) {
    const int cols = terminal ? nx : nx + nu;
    StageValues v;
    v.next.setZero(nx);
    v.next_x.setZero(nx, nx);
    v.next_u.setZero(nx, nu);
    v.cost_grad.setZero(cols);
    v.g.setZero(ng);
    v.g_jac.setZero(ng, cols);
    return v;
  }
};

/// How far an accepted plan may break a hard row or the dynamics (units of the rows): the real-time
/// iteration's acceptance and Ipopt's constraint-violation tolerances. Problems tighten their nonlinear hard
/// rows by it (control/constraint_terms.hpp), so a plan accepted at this tolerance still keeps the rows.
constexpr double kHardRowTolerance = 1e-6;

struct ConstraintBounds {
  VectorXd lo, hi;         ///< ng entries each; -inf / +inf for one-sided rows
  std::vector<bool> soft;  ///< ng entries; true: relaxed by the L1 penalty
  /// `rows` hard rows g >= 0, the form of every separation function; callers adjust the rest.
  static ConstraintBounds nonnegative(int rows) {
    ConstraintBounds b;
    b.lo.setZero(rows);
    b.hi.setConstant(rows, std::numeric_limits<double>::infinity());
    b.soft.assign(rows, false);
    return b;
  }
};

/// What a problem keeps between the calls of one stage's evaluation (caches of intermediate results, scratch).
/// The caller owns one per stage (StageProblem::make_data), so a problem is immutable while it is evaluated and
/// two solvers, or two threads, can evaluate it at once with their own data (the model/data split).
struct StageData {
  virtual ~StageData() = default;
};

class StageProblem {
 public:
  virtual ~StageProblem() = default;

  /// The data stage k's evaluation needs; a problem without caches gets the empty base.
  virtual std::unique_ptr<StageData> make_data(int /*stage*/) const { return std::make_unique<StageData>(); }

  virtual int state_dim() const = 0;
  virtual int input_dim() const = 0;
  virtual int horizon() const = 0;
  /// Optional: the state's blocks (sizes summing to state_dim()) in which the dynamics and the stage
  /// Hessians' state parts are block diagonal and each row's state part lies in one block (a team's object
  /// and agents); the QP then keeps the Riccati recursion's P in block form (OcpQpDims::state_blocks). The
  /// QP checks the structure at each solve and uses the dense recursion where it does not hold.
  virtual std::vector<int> state_blocks() const { return {}; }
  /// Rows of g_k, k = 0 .. N (k = N: terminal). Fixed for the problem's life (the sparsity is frozen).
  virtual int constraint_dim(int stage) const = 0;
  virtual ConstraintBounds constraint_bounds(int stage) const = 0;
  /// Bounds on x_k (k = 1 .. N) and u_k (k = 0 .. N-1); -inf / +inf where there is none.
  virtual void state_bounds(int stage, VectorXd& lo, VectorXd& hi) const = 0;
  virtual void input_bounds(int stage, VectorXd& lo, VectorXd& hi) const = 0;
  /// Weight of the L1 penalty on soft rows (cost per unit of violation).
  virtual double soft_penalty() const { return 1e3; }

  /// A problem's parameters (a leader's plan, other agents' predictions) are set between solves. These count
  /// their changes: of parameters that move only the values of some rows (refresh_parameter_rows() brings a
  /// stage evaluated before up to date), and of parameters that move derivatives too (evaluate again).
  virtual unsigned long value_parameter_version() const { return 0; }
  virtual unsigned long derivative_parameter_version() const { return 0; }
  /// Rewrites out.g's rows that depend on value parameters, at the point of the stage's last evaluate().
  virtual void refresh_parameter_rows(int /*stage*/, const ConstVec& /*x*/, StageData& /*data*/, StageValues& /*out*/) const {}

  /// True when the stages 1 .. N-1 are one function of (x_k, u_k), but for the rows refresh_parameter_rows()
  /// rewrites, and their data interchangeable (make_data the same for every such k): a stage's evaluation then
  /// serves the stage before it at the same point, so the real-time iteration's preparation takes the
  /// post-step evaluation of stage k + 1 for stage k after the shift instead of evaluating again.
  virtual bool stages_alike() const { return false; }

  /// Values and first derivatives at stage k; at k = N, u is empty and `next`/`next_*` are untouched.
  virtual void evaluate(int stage, const ConstVec& x, const ConstVec& u, StageData& data, StageValues& out) const = 0;
  /// H (overwritten) = cost_weight * d2 l_k + sum_i dyn_mult_i d2 F_k,i + sum_j con_mult_j d2 g_k,j,
  /// with respect to [x; u] ((nx + nu) square; terminal: nx square). Both triangles are written.
  virtual void lagrangian_hessian(int stage, const ConstVec& x, const ConstVec& u, double cost_weight,
                                  const ConstVec& dyn_mult, const ConstVec& con_mult, StageData& data,
                                  MatrixXd& hessian) const = 0;
};

}  // namespace coop::ocp
