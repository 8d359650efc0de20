#pragma once
// The one Ipopt adapter: solves a MultipleShootingNlp, keeps one IpoptApplication alive across solves and
// warm-starts primal and dual variables from the previous solution shifted by one stage. Ipopt's headers
// stay in the .cpp.
#include <memory>
#include <string>

#include "coop/ocp/solve_result.hpp"
#include "coop/ocp/transcription.hpp"

namespace coop::ocp {

struct IpoptSettings {
  double tolerance = 1e-8;            ///< Ipopt tol
  double acceptable_tolerance = 1e-6;
  int max_iterations = 200;
  double max_wall_time_s = 1.0;       ///< time budget of one solve
  bool warm_start = true;
  bool derivative_check = false;      ///< Ipopt's own second-order derivative test (slow; for tests)
  int print_level = 0;
  std::string linear_solver = "mumps";
};

class IpoptSolver {
 public:
  IpoptSolver(MultipleShootingNlp& nlp, IpoptSettings settings = {});
  ~IpoptSolver();
  IpoptSolver(const IpoptSolver&) = delete;
  IpoptSolver& operator=(const IpoptSolver&) = delete;

  /// Solves from the stored guess (the previous solution shifted, once there is one) with x_0 fixed to
  /// `initial_state`. The primal guess of the very first solve is `initial_guess` (or the state repeated).
  SolveResult solve(const VectorXd& initial_state);
  /// Sets the primal guess for the next solve and forgets the dual one (a cold start).
  void set_guess(const VectorXd& z);
  /// The last solution (or the last iterate, when the solve failed).
  const VectorXd& solution() const;
  /// Its constraint multipliers (the NLP's rows, Lagrangian f + lambda' c).
  const VectorXd& constraint_multipliers() const;
  bool has_solution() const;
  void set_time_budget(double seconds);
  /// Moves the stored primal and dual solution one stage earlier: the next solve's warm start.
  void shift();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coop::ocp
