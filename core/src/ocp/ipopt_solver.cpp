#include "coop/ocp/ipopt_solver.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <chrono>
#include <cmath>
#include <limits>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cstring>

#include "coop/core/error.hpp"

namespace coop::ocp {
namespace {
// Set while Ipopt runs in this thread (see getrusage below).
thread_local bool inside_ipopt = false;
}  // namespace
}  // namespace coop::ocp

// Ipopt 3.11 times every phase of every iteration with getrusage(RUSAGE_SELF), for statistics we never read
// (our time budget is wall-clock, see Tnlp::intermediate_callback). On these VMs the system call is slow:
// measured, it was a third of a DNMPC solve (perf, docs/ocp.md). While Ipopt runs in this thread, the
// process's getrusage answers from the monotonic clock (vDSO, no system call); everywhere else it is the
// real system call. The dynamic linker binds libipopt's getrusage to this definition because the
// executable that links coop_core exports it.
extern "C" int getrusage(int who, struct rusage* usage) {
  if (coop::ocp::inside_ipopt && who == RUSAGE_SELF && usage != nullptr) {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    std::memset(usage, 0, sizeof *usage);
    usage->ru_utime.tv_sec = now.tv_sec;
    usage->ru_utime.tv_usec = now.tv_nsec / 1000;
    return 0;
  }
  return static_cast<int>(syscall(SYS_getrusage, who, usage));
}

namespace coop::ocp {
namespace {

constexpr double kIpoptInfinity = 2e19;  // beyond Ipopt's nlp_*_bound_inf (1e19): no bound

double to_ipopt_bound(double v) {
  if (std::isinf(v)) return v > 0 ? kIpoptInfinity : -kIpoptInfinity;
  return v;
}

// The TNLP view of a MultipleShootingNlp; holds the guess and the last solution, primal and dual.
class Tnlp : public Ipopt::TNLP {
 public:
  explicit Tnlp(MultipleShootingNlp& nlp) : nlp_(nlp) {
    const int n = nlp.num_variables(), m = nlp.num_constraints();
    z_.setZero(n);
    z_lower_mult_.setZero(n);
    z_upper_mult_.setZero(n);
    lambda_.setZero(m);
  }

  VectorXd initial_state;
  VectorXd z_, z_lower_mult_, z_upper_mult_, lambda_;
  bool has_duals = false;
  bool finalized = false;
  int iterations = 0;
  double objective = 0.0;
  // Our own time budget: Ipopt 3.11's max_cpu_time counts from the application's first solve, not from
  // this one, so a reused application runs out of it after a few samples.
  std::chrono::steady_clock::time_point deadline;
  bool out_of_time = false;
  Ipopt::SolverReturn solver_return = Ipopt::INTERNAL_ERROR;

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = nlp_.num_variables();
    m = nlp_.num_constraints();
    nnz_jac = nlp_.jacobian_nonzeros();
    nnz_h = nlp_.hessian_nonzeros();
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    VectorXd zl, zu, cl, cu;
    nlp_.bounds(initial_state, zl, zu, cl, cu);
    for (int i = 0; i < n; ++i) {
      x_l[i] = to_ipopt_bound(zl(i));
      x_u[i] = to_ipopt_bound(zu(i));
    }
    for (int i = 0; i < m; ++i) {
      g_l[i] = to_ipopt_bound(cl(i));
      g_u[i] = to_ipopt_bound(cu(i));
    }
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_l,
                          Ipopt::Number* z_u, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override {
    if (init_x) Eigen::Map<VectorXd>(x, n) = z_;
    if (init_z) {
      Eigen::Map<VectorXd>(z_l, n) = z_lower_mult_;
      Eigen::Map<VectorXd>(z_u, n) = z_upper_mult_;
    }
    if (init_lambda) Eigen::Map<VectorXd>(lambda, m) = lambda_;
    return true;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = nlp_.objective(x);
    return std::isfinite(f);
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    nlp_.objective_gradient(x, grad);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    nlp_.constraints(x, g);
    return Eigen::Map<const VectorXd>(g, m).allFinite();
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index nele, Ipopt::Index* rows,
                  Ipopt::Index* cols, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < nele; ++i) {
        rows[i] = nlp_.jacobian_rows()[i];
        cols[i] = nlp_.jacobian_cols()[i];
      }
      return true;
    }
    nlp_.jacobian_values(x, values);
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index nele, Ipopt::Index* rows, Ipopt::Index* cols,
              Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < nele; ++i) {
        rows[i] = nlp_.hessian_rows()[i];
        cols[i] = nlp_.hessian_cols()[i];
      }
      return true;
    }
    nlp_.hessian_values(x, obj_factor, lambda, values);
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index iter, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations = iter;
    if (std::chrono::steady_clock::now() > deadline) {
      out_of_time = true;
      return false;  // Ipopt stops with User_Requested_Stop
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* z_l,
                         const Ipopt::Number* z_u, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number* lambda,
                         Ipopt::Number obj, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solver_return = status;
    objective = obj;
    finalized = true;
    const Eigen::Map<const VectorXd> xv(x, n);
    if (!xv.allFinite()) return;  // keep the previous guess rather than NaN
    z_ = xv;
    z_lower_mult_ = Eigen::Map<const VectorXd>(z_l, n);
    z_upper_mult_ = Eigen::Map<const VectorXd>(z_u, n);
    lambda_ = Eigen::Map<const VectorXd>(lambda, m);
    has_duals = true;
  }

 private:
  MultipleShootingNlp& nlp_;
};

SolveStatus map_status(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return SolveStatus::solved;
    case Ipopt::Solved_To_Acceptable_Level: return SolveStatus::acceptable;
    case Ipopt::Maximum_Iterations_Exceeded: return SolveStatus::iteration_limit;
    case Ipopt::Maximum_CpuTime_Exceeded: return SolveStatus::time_limit;
    case Ipopt::Infeasible_Problem_Detected: return SolveStatus::infeasible;
    default: return SolveStatus::failed;
  }
}

}  // namespace

struct IpoptSolver::Impl {
  MultipleShootingNlp nlp;
  IpoptSettings settings;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<Tnlp> tnlp;
  bool structure_known = false;
  bool has_solution = false;
  StageTrajectory solution;  // per stage, written after each solve
  Impl(const StageProblem& p, IpoptSettings s) : nlp(p), settings(std::move(s)) {}
  void set_flat_guess(const VectorXd& z);
  void read_solution();
};

IpoptSolver::IpoptSolver(const StageProblem& problem, IpoptSettings settings)
    : impl_(std::make_unique<Impl>(problem, std::move(settings))) {
  auto& app = impl_->app;
  app = IpoptApplicationFactory();
  const IpoptSettings& s = impl_->settings;
  auto opts = app->Options();
  bool ok = opts->SetNumericValue("tol", s.tolerance) && opts->SetNumericValue("acceptable_tol", s.acceptable_tolerance) &&
            opts->SetNumericValue("constr_viol_tol", kHardRowTolerance) &&
            opts->SetNumericValue("acceptable_constr_viol_tol", kHardRowTolerance) &&
            opts->SetIntegerValue("max_iter", s.max_iterations) && opts->SetNumericValue("max_cpu_time", 1e6) &&
            opts->SetIntegerValue("print_level", s.print_level) && opts->SetStringValue("sb", "yes") &&
            opts->SetStringValue("linear_solver", s.linear_solver) &&
            opts->SetStringValue("hessian_approximation", "exact") && opts->SetIntegerValue("acceptable_iter", 5) &&
            opts->SetStringValue("mu_strategy", "adaptive") && opts->SetIntegerValue("mumps_mem_percent", 10) && opts->SetNumericValue("bound_relax_factor", 0.0);
  if (s.warm_start)
    ok = ok && opts->SetStringValue("warm_start_init_point", "yes") &&
         opts->SetNumericValue("warm_start_bound_push", 1e-6) && opts->SetNumericValue("warm_start_mult_bound_push", 1e-6) &&
         opts->SetNumericValue("warm_start_bound_frac", 1e-6) && opts->SetNumericValue("warm_start_slack_bound_push", 1e-6) &&
         opts->SetNumericValue("warm_start_slack_bound_frac", 1e-6);
  if (s.derivative_check)
    ok = ok && opts->SetStringValue("derivative_test", "second-order") &&
         opts->SetNumericValue("derivative_test_tol", 1e-5) && opts->SetIntegerValue("print_level", 4);
  if (!ok) throw Error("IpoptSolver: Ipopt refused an option (is linear_solver '" + s.linear_solver + "' available?)");
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw Error("IpoptSolver: Ipopt failed to initialize");
  impl_->tnlp = new Tnlp(impl_->nlp);
}

IpoptSolver::~IpoptSolver() = default;

void IpoptSolver::Impl::set_flat_guess(const VectorXd& z) {
  tnlp->z_ = z;
  tnlp->z_lower_mult_.setZero();
  tnlp->z_upper_mult_.setZero();
  tnlp->lambda_.setZero();
  tnlp->has_duals = false;
}

void IpoptSolver::set_guess(const StageTrajectory& guess) {
  const int n = impl_->nlp.problem().horizon();
  if (static_cast<int>(guess.states.size()) != n + 1 || static_cast<int>(guess.inputs.size()) != n)
    throw Error("IpoptSolver::set_guess: expected " + std::to_string(n + 1) + " states and " + std::to_string(n) + " inputs");
  impl_->set_flat_guess(impl_->nlp.join(guess.states, guess.inputs));
}

void IpoptSolver::Impl::read_solution() {
  const StageProblem& p = nlp.problem();
  const int n = p.horizon();
  nlp.split(tnlp->z_, solution.states, solution.inputs);
  solution.dynamics.resize(n);
  solution.rows.resize(n + 1);
  for (int k = 0; k <= n; ++k) {
    if (k < n) solution.dynamics[k] = tnlp->lambda_.segment(nlp.dynamics_row(k), p.state_dim());
    solution.rows[k] = tnlp->lambda_.segment(nlp.path_row(k), p.constraint_dim(k));
  }
}

const StageTrajectory& IpoptSolver::solution() const { return impl_->solution; }
const MultipleShootingNlp& IpoptSolver::nlp() const { return impl_->nlp; }

void IpoptSolver::set_time_budget(double seconds) {
  if (!(seconds > 0)) throw Error("IpoptSolver: the time budget must be > 0 s");
  impl_->settings.max_wall_time_s = seconds;
}

bool IpoptSolver::has_solution() const { return impl_->has_solution; }

void IpoptSolver::shift() {
  Tnlp& t = *impl_->tnlp;
  t.z_ = impl_->nlp.shift_primal(t.z_);
  t.z_lower_mult_ = impl_->nlp.shift_primal(t.z_lower_mult_);
  t.z_upper_mult_ = impl_->nlp.shift_primal(t.z_upper_mult_);
  t.lambda_ = impl_->nlp.shift_constraint_multipliers(t.lambda_);
}

SolveResult IpoptSolver::solve(const VectorXd& initial_state) {
  Tnlp& t = *impl_->tnlp;
  t.initial_state = initial_state;
  t.z_.head(initial_state.size()) = initial_state;
  t.finalized = false;
  t.iterations = 0;
  t.out_of_time = false;
  const bool warm = impl_->settings.warm_start && t.has_duals;
  impl_->app->Options()->SetStringValue("warm_start_init_point", warm ? "yes" : "no");
  const auto start = std::chrono::steady_clock::now();
  t.deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(impl_->settings.max_wall_time_s));
  Ipopt::ApplicationReturnStatus status;
  inside_ipopt = true;
  try {
    status = impl_->structure_known ? impl_->app->ReOptimizeTNLP(impl_->tnlp) : impl_->app->OptimizeTNLP(impl_->tnlp);
  } catch (const std::exception& e) {
    inside_ipopt = false;
    throw Error(std::string("IpoptSolver: Ipopt threw: ") + e.what());
  }
  inside_ipopt = false;
  impl_->structure_known = true;
  SolveResult r;
  r.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.status = t.out_of_time ? SolveStatus::time_limit : map_status(status);
  r.iterations = t.iterations;
  r.objective = t.objective;
  r.max_slack = impl_->nlp.max_slack(t.z_);
  r.solver = SolverKind::ipopt;
  if (r.usable()) impl_->has_solution = true;
  impl_->read_solution();
  return r;
}

}  // namespace coop::ocp
