#pragma once
// The receding-horizon loop around one StageProblem: solve warm-started from the previous solution shifted
// by one step, with Ipopt or with the structured SQP (converged, or one real-time iteration per sample).
// The SQP starts from an Ipopt solution: at start-up, and whenever it reports trouble (QP not solved, no
// descent, a plan that breaks the constraints), that step is solved with Ipopt from the last good plan and
// the SQP resumes from Ipopt's solution. When Ipopt fails too or runs out of its time budget, the previous
// plan shifted by one step is returned (the thesis' feasible candidate, (3.114)) and flagged (also when a
// failed real-time step leaves under a quarter of the time budget: Ipopt gets what is left); once no
// planned input is left, the command is zero (stop). A returned input is always finite and inside its bounds.
#include <memory>
#include <vector>

#include "coop/ocp/ipopt_solver.hpp"
#include "coop/ocp/ocp_solver.hpp"
#include "coop/ocp/sqp_solver.hpp"
#include "coop/ocp/stage_problem.hpp"
#include "coop/policy/object_plan.hpp"

namespace coop::control {

using Eigen::VectorXd;

/// A controller's prediction over its horizon, k = 0 .. N.
struct Plan {
  std::vector<VectorXd> states;  ///< x_0 .. x_N of the OCP
  std::vector<VectorXd> inputs;  ///< u_0 .. u_{N-1}
  policy::PlanSource source = policy::PlanSource::stopped;
  int shifts = 0;                ///< steps since the plan was solved (0 when solved now)
  ocp::SolveResult result;       ///< this step's solve, whatever became of it
};

struct SolverSettings {
  ocp::SolverKind kind = ocp::SolverKind::ipopt;
  ocp::IpoptSettings ipopt;  ///< also the start-up and fallback solver of sqp / rti
  ocp::SqpSettings sqp;
  /// Budget of the very first (cold) solve, when longer than the Ipopt budget: it happens before the robots
  /// move (the sim's cycle 0 waits for it), so on the real-time clock it need not fit a period. 0: none.
  double startup_time_budget_s = 0.0;
};

class MpcController {
 public:
  MpcController(std::unique_ptr<ocp::StageProblem> problem, SolverSettings settings);
  MpcController(std::unique_ptr<ocp::StageProblem> problem, ocp::IpoptSettings settings);
  virtual ~MpcController();

  /// The part of the next step that needs no measured state (the real-time iteration's preparation: the warm
  /// start shifted and linearized), e.g. while a follower waits for its leader's plan. step() does it when
  /// it was not called. Nothing for Ipopt.
  void prepare();
  /// One sampling period: solve from `state`, return the plan whose inputs[0] is to be applied.
  const Plan& step(const VectorXd& state);
  const Plan& plan() const { return plan_; }
  ocp::StageProblem& problem() { return *problem_; }
  const ocp::StageProblem& problem() const { return *problem_; }
  /// Changes the time budget of the following solves (s).
  void set_time_budget(double seconds);
  ocp::SolverKind solver_kind() const { return kind_; }
  /// Steps whose SQP / RTI solve was replaced by Ipopt (start-up excluded).
  int ipopt_fallbacks() const { return ipopt_fallbacks_; }
  /// Primal guess for the next solve (e.g. the state held still, or another controller's plan moved on to
  /// the next step); without one the first solve starts from the state repeated.
  void set_initial_guess(const std::vector<VectorXd>& states, const std::vector<VectorXd>& inputs);
  /// Labels this step's plan (a caller that knows more of it than the solver: DnmpcAgent's recovery).
  void label_plan(policy::PlanSource source) { plan_.source = source; }
  /// After a failed real-time step Ipopt gets what is left of the step's time budget; with less than this
  /// share of it left, the step returns the previous plan moved on instead (Ipopt starts the next step).
  static constexpr double kFallbackBudgetShare = 0.25;

 private:
  void shift_plan();
  VectorXd clamp_input(int stage, const VectorXd& u) const;
  void clamp_in_place(int stage, VectorXd& u) const;
  ocp::SolveResult solve_with_ipopt(const VectorXd& state);
  void take_plan(const ocp::StageTrajectory& solution);  // a solved plan, inputs clamped
  void load_primary_from_ipopt();

  std::unique_ptr<ocp::StageProblem> problem_;
  ocp::IpoptSolver ipopt_;                 // the start-up and fallback solver (and the solver, for kind ipopt)
  ocp::SolverKind kind_;
  std::unique_ptr<ocp::OcpSolver> primary_;  // sqp / rti
  bool primary_ready_ = false;  // its iterate is a good plan (moved on by one step per sample)
  bool prepared_ = false;       // prepare() ran for the coming step
  int ipopt_fallbacks_ = 0;
  double time_budget_s_, startup_time_budget_s_;
  Plan plan_;
  bool started_ = false;
  bool guess_ready_ = false;       // Ipopt's guess is already the one for the next step
  ocp::StageTrajectory last_good_;  // the last usable plan (empty: none), moved on by one step per fallback
  std::vector<VectorXd> u_lo_, u_hi_;  // input bounds per stage
};

}  // namespace coop::control
