#pragma once
// The one Ipopt adapter, an OcpSolver: transcribes the StageProblem (MultipleShootingNlp), keeps one
// IpoptApplication alive across solves and warm-starts primal and dual variables from the previous solution
// shifted by one stage. Ipopt's headers stay in the .cpp; Ipopt's flat vectors stay inside.
#include <memory>
#include <string>

#include "coop/ocp/ocp_solver.hpp"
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

class IpoptSolver : public OcpSolver {
 public:
  /// Transcribes `problem` (MultipleShootingNlp) and keeps one IpoptApplication for every solve.
  IpoptSolver(const StageProblem& problem, IpoptSettings settings = {});
  ~IpoptSolver() override;
  IpoptSolver(const IpoptSolver&) = delete;
  IpoptSolver& operator=(const IpoptSolver&) = delete;

  SolverKind kind() const override { return SolverKind::ipopt; }
  /// The primal guess of the next solve (soft rows' slacks at zero); the dual one is forgotten (a cold start).
  /// Before any guess, the first solve starts from zero.
  void set_guess(const StageTrajectory& guess) override;
  /// Moves the stored primal and dual solution (or guess) one stage earlier: the next solve's warm start.
  void shift() override;
  /// Solves from the stored guess with x_0 fixed to `initial_state`.
  SolveResult solve(const VectorXd& initial_state) override;
  /// The last solution per stage with its multipliers (after a failed solve: the last iterate).
  const StageTrajectory& solution() const override;
  bool has_solution() const override;
  void set_time_budget(double seconds) override;
  /// The transcription (layouts, slacks).
  const MultipleShootingNlp& nlp() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coop::ocp
