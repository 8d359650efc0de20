#pragma once
// What one solve of an OCP did, whichever solver made it.
#include <optional>
#include <string>

namespace coop::ocp {

enum class SolveStatus { solved, acceptable, iteration_limit, time_limit, infeasible, failed };
std::string to_string(SolveStatus s);
/// The status to_string names (the file and IDL edge), or none.
std::optional<SolveStatus> parse_solve_status(const std::string& text);

/// The solvers behind MpcController (docs/ocp.md): Ipopt, converged SQP, or the real-time iteration.
enum class SolverKind { ipopt, sqp, rti };
std::string to_string(SolverKind s);
std::optional<SolverKind> parse_solver_kind(const std::string& text);

struct SolveResult {
  SolveStatus status = SolveStatus::failed;
  SolverKind solver = SolverKind::ipopt;  ///< the solver whose plan this is (after a fallback: Ipopt)
  int iterations = 0;
  int qp_iterations = 0;      ///< sqp / rti: the interior-point iterations of its QPs
  double solve_time_s = 0.0;  ///< wall time of the whole call
  double objective = 0.0;
  double max_slack = 0.0;     ///< largest soft-constraint violation
  std::string trouble;        ///< when not usable and the solver can tell: what went wrong
  bool usable() const { return status == SolveStatus::solved || status == SolveStatus::acceptable; }
};

}  // namespace coop::ocp
