#pragma once
// The receding-horizon loop around one StageProblem: solve with Ipopt warm-started from the previous
// solution shifted by one step; when Ipopt fails or runs out of its time budget, return the previous plan
// shifted by one step (the thesis' feasible candidate, (3.114)) and say so; once no planned input is left,
// command zero (stop). A returned input is always finite and inside its bounds.
#include <memory>
#include <vector>

#include "coop/ocp/ipopt_solver.hpp"
#include "coop/ocp/stage_problem.hpp"
#include "coop/ocp/transcription.hpp"

namespace coop::control {

using Eigen::VectorXd;

enum class PlanSource { solved, fallback, stopped };
std::string to_string(PlanSource s);

/// A controller's prediction over its horizon, k = 0 .. N.
struct Plan {
  std::vector<VectorXd> states;  ///< x_0 .. x_N of the OCP
  std::vector<VectorXd> inputs;  ///< u_0 .. u_{N-1}
  PlanSource source = PlanSource::stopped;
  int shifts = 0;                ///< steps since the plan was solved (0 when solved now)
  ocp::SolveResult result;       ///< this step's solve, whatever became of it
};

class MpcController {
 public:
  MpcController(std::unique_ptr<ocp::StageProblem> problem, ocp::IpoptSettings settings);
  virtual ~MpcController();

  /// One sampling period: solve from `state`, return the plan whose inputs[0] is to be applied.
  const Plan& step(const VectorXd& state);
  const Plan& plan() const { return plan_; }
  ocp::StageProblem& problem() { return *problem_; }
  const ocp::StageProblem& problem() const { return *problem_; }
  /// Changes the time budget of the following solves (s).
  void set_time_budget(double seconds);
  /// Primal guess for the first solve (e.g. the state held still); otherwise the state is repeated.
  void set_initial_guess(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs);

 private:
  void shift_plan();
  VectorXd clamp_input(int stage, const VectorXd& u) const;

  std::unique_ptr<ocp::StageProblem> problem_;
  ocp::MultipleShootingNlp nlp_;
  ocp::IpoptSolver solver_;
  Plan plan_;
  bool started_ = false;
  bool guess_ready_ = false;  // the solver's guess is already the one for the next step
  VectorXd last_good_;        // the last usable solution, moved on by one step per fallback
};

}  // namespace coop::control
