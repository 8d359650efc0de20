#pragma once
// The one interface of the OCP solvers (Ipopt, the structured SQP, its real-time iteration): a guess in, a
// solve from the measured state, the solution out per stage with its multipliers, a shift for the next
// sample's warm start. MpcController keeps only the bookkeeping and the fallback policy around it.
//
// Multipliers, everywhere: the Lagrangian is  f + sum_k pi_k' (F_k(x_k, u_k) - x_{k+1}) + sum_k mu_k' g_k
// (Ipopt's sign): `dynamics` pi_k (N of nx), `rows` mu_k (ng_k per stage, k = 0 .. N).
//
// The solve is split as acados' RTI is: prepare() does what needs no measured state (linearize the stages
// k >= 1 at the warm start), solve(x0) the rest (stage 0 and the QP). A problem's parameters (a leader's plan)
// may be set between the two: rows whose values depend on them are refreshed, their derivatives re-evaluated
// where they depend on them too (StageProblem::parameter_version). solve() prepares when prepare() was not called.
#include <vector>

#include <Eigen/Core>

#include "coop/ocp/solve_result.hpp"

namespace coop::ocp {

/// A trajectory over the horizon with its multipliers (empty multipliers: not known, a cold dual start).
struct StageTrajectory {
  std::vector<Eigen::VectorXd> states;    ///< x_0 .. x_N
  std::vector<Eigen::VectorXd> inputs;    ///< u_0 .. u_{N-1}
  std::vector<Eigen::VectorXd> dynamics;  ///< pi_0 .. pi_{N-1}, of x_{k+1} = F_k(x_k, u_k)
  std::vector<Eigen::VectorXd> rows;      ///< mu_0 .. mu_N, of the path and terminal rows
  /// Moved one stage earlier, the last stage repeated (the last input kept), as every solver's shift().
  StageTrajectory shifted() const;
};

class OcpSolver {
 public:
  virtual ~OcpSolver() = default;
  virtual SolverKind kind() const = 0;
  /// The next solve's starting point (inputs clipped into their bounds by solvers that need it).
  virtual void set_guess(const StageTrajectory& guess) = 0;
  /// Moves the stored solution (or guess) one stage earlier: the next sample's warm start.
  virtual void shift() = 0;
  /// The work of the next solve that needs no measured state (nothing for solvers that cannot split).
  virtual void prepare() {}
  /// One solve with x_0 = initial_state.
  virtual SolveResult solve(const Eigen::VectorXd& initial_state) = 0;
  /// The last solution (after a failed solve: the last iterate).
  virtual const StageTrajectory& solution() const = 0;
  /// A solve has succeeded since construction.
  virtual bool has_solution() const = 0;
  /// Wall-clock budget of one solve (s).
  virtual void set_time_budget(double seconds) = 0;
};

}  // namespace coop::ocp
