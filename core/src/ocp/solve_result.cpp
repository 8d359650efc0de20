#include "coop/ocp/solve_result.hpp"

#include "coop/core/names.hpp"

namespace coop::ocp {

std::string to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::solved: return "solved";
    case SolveStatus::acceptable: return "acceptable";
    case SolveStatus::iteration_limit: return "iteration_limit";
    case SolveStatus::time_limit: return "time_limit";
    case SolveStatus::infeasible: return "infeasible";
    case SolveStatus::failed: return "failed";
  }
  return "failed";
}

std::string to_string(SolverKind s) {
  switch (s) {
    case SolverKind::ipopt: return "ipopt";
    case SolverKind::sqp: return "sqp";
    case SolverKind::rti: return "rti";
  }
  return "ipopt";
}

std::optional<SolveStatus> parse_solve_status(const std::string& text) {
  return parse_name(text, {SolveStatus::solved, SolveStatus::acceptable, SolveStatus::iteration_limit,
                           SolveStatus::time_limit, SolveStatus::infeasible, SolveStatus::failed});
}

std::optional<SolverKind> parse_solver_kind(const std::string& text) {
  return parse_name(text, {SolverKind::ipopt, SolverKind::sqp, SolverKind::rti});
}

}  // namespace coop::ocp
