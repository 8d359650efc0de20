// The structured QP solver (Riccati interior point) against Ipopt on the same QPs, written as StageProblems:
// random well-posed OCP QPs with bounds, general rows, soft rows and rows that cannot all hold.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "coop/core/error.hpp"
#include "coop/ocp/ipopt_solver.hpp"
#include "coop/ocp/ocp_qp.hpp"
#include "coop/ocp/transcription.hpp"

using namespace coop;
using namespace coop::ocp;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// An OcpQp seen as a StageProblem, so that Ipopt can solve it through the same transcription.
class QpAsStageProblem : public StageProblem {
 public:
  explicit QpAsStageProblem(const OcpQp& qp) : qp_(qp) {}
  int state_dim() const override { return qp_.dims.nx; }
  int input_dim() const override { return qp_.dims.nu; }
  int horizon() const override { return qp_.dims.horizon; }
  int constraint_dim(int k) const override { return qp_.dims.ng[k]; }
  ConstraintBounds constraint_bounds(int k) const override {
    ConstraintBounds b;
    b.lo = qp_.g_lo[k];
    b.hi = qp_.g_hi[k];
    for (char c : qp_.soft[k]) b.soft.push_back(c != 0);
    return b;
  }
  void state_bounds(int k, VectorXd& lo, VectorXd& hi) const override {
    lo = qp_.z_lo[k].head(qp_.dims.nx);
    hi = qp_.z_hi[k].head(qp_.dims.nx);
  }
  void input_bounds(int k, VectorXd& lo, VectorXd& hi) const override {
    lo = qp_.z_lo[k].tail(qp_.dims.nu);
    hi = qp_.z_hi[k].tail(qp_.dims.nu);
  }
  double soft_penalty() const override { return qp_.soft_penalty; }
  void evaluate(int k, const ConstVec& x, const ConstVec& u, StageData&, StageValues& out) const override {
    VectorXd z(qp_.nz(k));
    z << x, u;
    out.cost = 0.5 * z.dot(qp_.H[k] * z) + qp_.h[k].dot(z);
    out.cost_grad = qp_.H[k] * z + qp_.h[k];
    if (k < qp_.dims.horizon) {
      out.next = qp_.A[k] * x + qp_.B[k] * u + qp_.b[k];
      out.next_x = qp_.A[k];
      out.next_u = qp_.B[k];
    }
    out.g = qp_.G[k] * z;
    out.g_jac = qp_.G[k];
  }
  void lagrangian_hessian(int k, const ConstVec&, const ConstVec&, double w, const ConstVec&, const ConstVec&,
                          StageData&, MatrixXd& hessian) const override {
    hessian = w * qp_.H[k];
  }

 private:
  const OcpQp& qp_;
};

/// A random QP that is feasible by construction: bounds and rows are placed around a trajectory that keeps
/// the dynamics; the cost pulls away from it, so that some of them are active at the solution.
/// With `blocks` > 0, each general row r touches one block of the state (block r % blocks of nx / blocks
/// entries) and the input: a team's rows, each on one agent's joints.
OcpQp random_qp(std::mt19937& rng, int nx, int nu, int n, int ng, bool with_soft, int blocks = 0, bool identity_a = false) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto rnd = [&](int r, int c) { return MatrixXd(MatrixXd::NullaryExpr(r, c, [&] { return uni(rng); })); };
  auto margin = [&] { return 0.1 + 0.3 * (1.0 + uni(rng)); };
  OcpQpDims d{nx, nu, n, std::vector<int>(n + 1, ng), {}};
  OcpQp qp(d);
  qp.x_init = 0.5 * rnd(nx, 1);
  VectorXd x = qp.x_init;
  for (int k = 0; k <= n; ++k) {
    const int m = qp.nz(k);
    MatrixXd L = rnd(m, m);
    if (blocks > 0) {  // L x-block diagonal and no x-u block: H's state part block diagonal, its cross part dense
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j < m; ++j)
          if (j >= nx || (i / (nx / blocks)) != (j / (nx / blocks))) L(i, j) = 0.0;
    }
    qp.H[k] = L * L.transpose() + 0.1 * MatrixXd::Identity(m, m);
    qp.h[k] = 3.0 * rnd(m, 1);
    VectorXd z(m);
    if (k < n) {
      qp.A[k] = MatrixXd::Identity(nx, nx) + (identity_a ? 0.0 : 0.3) * rnd(nx, nx);
      for (int i = 0; i < nx && blocks > 0; ++i)
        for (int j = 0; j < nx; ++j)
          if ((i / (nx / blocks)) != (j / (nx / blocks))) qp.A[k](i, j) = 0.0;
      qp.B[k] = rnd(nx, nu);
      qp.b[k] = 0.1 * rnd(nx, 1);
      const VectorXd u = 0.3 * rnd(nu, 1);
      z << x, u;
      x = qp.A[k] * x + qp.B[k] * u + qp.b[k];
    } else {
      z = x;
    }
    for (int j = 0; j < m; ++j) {
      qp.z_lo[k](j) = z(j) - margin();
      qp.z_hi[k](j) = z(j) + margin();
    }
    qp.z_lo[k](0) = -kInf;  // one-sided and free entries too
    if (m > 2) qp.z_hi[k](2) = kInf;
    qp.G[k] = rnd(ng, m);
    for (int r = 0; r < ng && blocks > 0; ++r) {
      const int width = nx / blocks, first = (r % blocks) * width;
      for (int j = 0; j < nx; ++j)
        if (j < first || j >= first + width) qp.G[k](r, j) = 0.0;
    }
    const VectorXd gz = qp.G[k] * z;
    for (int r = 0; r < ng; ++r) {
      qp.g_lo[k](r) = gz(r) - margin();
      qp.g_hi[k](r) = r % 2 ? kInf : gz(r) + margin();
    }
    if (with_soft && k > 0 && ng >= 2) {  // two rows that contradict each other by 0.3: only the soft one gives
      qp.G[k].row(1) = qp.G[k].row(0);
      qp.g_lo[k](0) = -kInf;
      qp.g_hi[k](0) = gz(0) - 0.15;
      qp.g_lo[k](1) = gz(0) + 0.15;
      qp.g_hi[k](1) = kInf;
      qp.soft[k][0] = 1;
    }
  }
  qp.soft_penalty = 10.0;
  return qp;
}

/// Ipopt's solution of the same QP, stage by stage.
std::vector<VectorXd> ipopt_solution(const OcpQp& qp) {
  QpAsStageProblem problem(qp);
  IpoptSettings s;
  s.tolerance = 1e-12;
  s.max_wall_time_s = 30;
  s.max_iterations = 500;
  s.warm_start = false;
  IpoptSolver ipopt(problem, s);
  const auto r = ipopt.solve(qp.x_init);
  EXPECT_TRUE(r.usable()) << to_string(r.status);
  std::vector<VectorXd> z(qp.dims.horizon + 1);
  const auto& sol = ipopt.solution();
  for (int k = 0; k <= qp.dims.horizon; ++k) {
    z[k].resize(qp.nz(k));
    z[k] << sol.states[k], (k < qp.dims.horizon ? sol.inputs[k] : VectorXd());
  }
  return z;
}

// the QP's objective at a solution without soft rows
double objective(const OcpQp& qp, const OcpQpSolution& sol) {
  double f = 0.0;
  for (int k = 0; k <= qp.dims.horizon; ++k) f += 0.5 * sol.z[k].dot(qp.H[k] * sol.z[k]) + qp.h[k].dot(sol.z[k]);
  return f;
}

void expect_same_as_ipopt(const OcpQp& qp, double tol) {
  OcpQpSolution sol(qp.dims);
  RiccatiIpm ipm(qp.dims);
  ASSERT_EQ(ipm.solve(qp, sol), QpStatus::solved) << sol.iterations << " iterations";
  EXPECT_LT(sol.iterations, 40);
  const auto ref = ipopt_solution(qp);
  for (int k = 0; k <= qp.dims.horizon; ++k)
    EXPECT_LE((sol.z[k] - ref[k]).lpNorm<Eigen::Infinity>(), tol) << "stage " << k << "\n" << sol.z[k].transpose()
                                                                   << "\n" << ref[k].transpose();
}

}  // namespace

TEST(RiccatiIpm, UnconstrainedQpIsTheLinearQuadraticRegulator) {
  // without rows the IPM is one Riccati solve: compare with the dense KKT system
  std::mt19937 rng(3);
  OcpQp qp = random_qp(rng, 3, 2, 6, 0, false);
  for (int k = 0; k <= 6; ++k) {
    qp.z_lo[k].setConstant(-kInf);
    qp.z_hi[k].setConstant(kInf);
  }
  OcpQpSolution sol(qp.dims);
  RiccatiIpm ipm(qp.dims);
  ASSERT_EQ(ipm.solve(qp, sol), QpStatus::solved);
  EXPECT_LE(sol.iterations, 2);
  // dense: variables [u_0, x_1, u_1, ..., x_N], equality rows x_{k+1} = A x_k + B u_k + b
  const int nx = 3, nu = 2, n = 6, nv = n * nu + n * nx;
  MatrixXd kkt = MatrixXd::Zero(nv + n * nx, nv + n * nx);
  VectorXd rhs = VectorXd::Zero(nv + n * nx);
  auto u_at = [&](int k) { return k * (nx + nu); };           // u_k
  auto x_at = [&](int k) { return (k - 1) * (nx + nu) + nu; };  // x_k, k >= 1
  for (int k = 0; k <= n; ++k) {
    const MatrixXd& H = qp.H[k];
    if (k == 0) {
      kkt.block(u_at(0), u_at(0), nu, nu) = H.bottomRightCorner(nu, nu);
      rhs.segment(u_at(0), nu) = -(qp.h[0].tail(nu) + H.bottomLeftCorner(nu, nx) * qp.x_init);
    } else if (k < n) {
      kkt.block(x_at(k), x_at(k), nx + nu, nx + nu) = H;
      rhs.segment(x_at(k), nx + nu) = -qp.h[k];
    } else {
      kkt.block(x_at(n), x_at(n), nx, nx) = H;
      rhs.segment(x_at(n), nx) = -qp.h[n];
    }
  }
  for (int k = 0; k < n; ++k) {
    const int row = nv + k * nx;
    kkt.block(row, x_at(k + 1), nx, nx) = -MatrixXd::Identity(nx, nx);
    kkt.block(row, u_at(k), nx, nu) = qp.B[k];
    rhs.segment(row, nx) = -qp.b[k];
    if (k == 0) rhs.segment(row, nx) -= qp.A[0] * qp.x_init;
    else kkt.block(row, x_at(k), nx, nx) = qp.A[k];
  }
  for (int k = 0; k < n; ++k) {
    const int row = nv + k * nx;
    kkt.block(x_at(k + 1), row, nx, nx) = -MatrixXd::Identity(nx, nx);
    kkt.block(u_at(k), row, nu, nx) = qp.B[k].transpose();
    if (k > 0) kkt.block(x_at(k), row, nx, nx) = qp.A[k].transpose();
  }
  const VectorXd dense = kkt.fullPivLu().solve(rhs);
  for (int k = 0; k < n; ++k) {
    EXPECT_LE((sol.z[k].tail(nu) - dense.segment(u_at(k), nu)).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_LE((sol.z[k + 1].head(nx) - dense.segment(x_at(k + 1), nx)).lpNorm<Eigen::Infinity>(), 1e-9);
    // the dynamics multipliers are the dense system's
    EXPECT_LE((sol.pi[k + 1] - dense.segment(nv + k * nx, nx)).lpNorm<Eigen::Infinity>(), 1e-8);
  }
}

TEST(RiccatiIpm, BoundsAndGeneralRowsMatchIpopt) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) expect_same_as_ipopt(random_qp(rng, 4, 2, 5, 3, false), 1e-6);
}

TEST(RiccatiIpm, SoftRowsGiveWayByTheirL1PenaltyAsInIpopt) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const OcpQp qp = random_qp(rng, 3, 3, 4, 3, true);
    expect_same_as_ipopt(qp, 1e-6);
    OcpQpSolution sol(qp.dims);
    RiccatiIpm(qp.dims).solve(qp, sol);
    EXPECT_GE(sol.max_slack, 0.3 - 1e-9) << "the contradicting rows are 0.3 apart";
  }
}

// The rows by their nonzeros (OcpQpSettings::sparse_rows, what a team's block rows take) against the dense
// products: the same iterates to round-off, and Ipopt's solution.
TEST(RiccatiIpm, RowsByTheirNonzerosGiveTheDenseSolution) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const OcpQp qp = random_qp(rng, 12, 2, 4, 6, false, 3);
    OcpQpSettings dense;
    dense.sparse_rows = false;
    OcpQpSolution a(qp.dims), b(qp.dims);
    RiccatiIpm by_rows(qp.dims), by_matrix(qp.dims, dense);
    const QpStatus sa = by_rows.solve(qp, a), sb = by_matrix.solve(qp, b);
    ASSERT_EQ(sb, QpStatus::solved) << "dense, trial " << trial << ": " << b.residuals.to_string();
    ASSERT_EQ(sa, QpStatus::solved) << "by rows, trial " << trial << ": " << a.residuals.to_string();
    EXPECT_EQ(a.iterations, b.iterations);
    for (int k = 0; k <= qp.dims.horizon; ++k) EXPECT_LE((a.z[k] - b.z[k]).lpNorm<Eigen::Infinity>(), 1e-10) << "stage " << k;
    if (trial % 2 == 0) expect_same_as_ipopt(qp, 1e-6);
  }
}

// The stage kernels compiled for the problem's sizes (OcpQpSettings::fixed_size_kernels) against those sized
// at run time, at each compiled size, with dense dynamics and with the kinematic agent's identity (by its
// nonzeros). The two round differently, and a QP solved to 1e-10 does not always pin its solution that
// closely (the 12 x 6 one with A = I: solutions 4e-7 and objectives 5e-9 apart, relative, on aarch64; 2e-9
// and 1e-12 on x86-64): the same objective to 1e-7, the solution to 1e-6 within two iterations, and Ipopt's.
TEST(RiccatiIpm, FixedSizeKernelsGiveTheRunTimeSizedSolution) {
  std::mt19937 rng(23);
  OcpQpSettings run_time;
  run_time.fixed_size_kernels = false;
  for (const auto& [nx, nu] : {std::pair{6, 6}, {12, 6}, {17, 5}, {22, 5}})
    for (const bool identity_a : {false, true}) {
      const OcpQp qp = random_qp(rng, nx, nu, 5, 3, false, 0, identity_a);
      OcpQpSolution a(qp.dims), b(qp.dims);
      RiccatiIpm fixed(qp.dims), sized(qp.dims, run_time);
      const std::string what = std::to_string(nx) + " x " + std::to_string(nu) + (identity_a ? ", A = I" : "");
      ASSERT_EQ(sized.solve(qp, b), QpStatus::solved) << what << ": " << b.residuals.to_string();
      ASSERT_EQ(fixed.solve(qp, a), QpStatus::solved) << what << ": " << a.residuals.to_string();
      EXPECT_NEAR(a.iterations, b.iterations, 2) << what;
      EXPECT_NEAR(objective(qp, a), objective(qp, b), 1e-7 * std::max(1.0, std::abs(objective(qp, b)))) << what;
      for (int k = 0; k <= qp.dims.horizon; ++k)
        EXPECT_LE((a.z[k] - b.z[k]).lpNorm<Eigen::Infinity>(), 1e-6) << what << ", stage " << k;
      expect_same_as_ipopt(qp, 1e-6);
    }
}

// A warm start (QpStart::previous_moved_on) on the next QP of a receding horizon: the last one moved on by a
// stage (its stage k + 1 now stage k, the last repeated) from its solution's x_1. It finds the cold start's
// solution; after a QP that was not solved the start is cold. What it saves is measured on the QPs it is for
// (RealTimeIteration.AFollowersWarmStartSolvesItsQpsInFewerIterations: under 0.8x the cold iterations): on
// random QPs like this one, whose A mixes the states, it takes about as many as a cold start (six of them:
// 77 or 82 iterations against 76 cold, as the factorization's rounding goes; this one 11 or 21 against 15,
// its warm solve stalling at a dual residual of 1.5e-10 in the second).
TEST(RiccatiIpm, AWarmStartFromTheLastQpMovedOnGivesTheColdSolution) {
  std::mt19937 rng(29);
  const OcpQp first = random_qp(rng, 6, 6, 8, 2, false);
  RiccatiIpm warm(first.dims), cold(first.dims);
  OcpQpSolution a(first.dims), b(first.dims);
  ASSERT_EQ(warm.solve(first, a), QpStatus::solved);
  OcpQp next = first;
  const int n = first.dims.horizon;
  for (int k = 0; k < n; ++k) {
    const int from = std::min(k + 1, n - 1);
    next.H[k] = first.H[from];
    next.h[k] = first.h[from];
    next.A[k] = first.A[from];
    next.B[k] = first.B[from];
    next.b[k] = first.b[from];
    next.z_lo[k] = first.z_lo[from];
    next.z_hi[k] = first.z_hi[from];
    next.G[k] = first.G[from];
    next.g_lo[k] = first.g_lo[from];
    next.g_hi[k] = first.g_hi[from];
  }
  next.x_init = a.z[1].head(first.dims.nx);
  for (auto& z : a.z) z.setZero();
  ASSERT_EQ(cold.solve(next, b), QpStatus::solved) << b.residuals.to_string();
  ASSERT_EQ(warm.solve(next, a, QpStart::previous_moved_on), QpStatus::solved) << a.residuals.to_string() << " " << a.iterations;
  for (int k = 0; k <= n; ++k) EXPECT_LE((a.z[k] - b.z[k]).lpNorm<Eigen::Infinity>(), 1e-6) << "stage " << k;
  // contradictory hard rows: not solved, and the solve after it starts cold (the same iterations as a cold one)
  OcpQp bad = next;
  bad.g_lo[2](0) = 1.0;
  bad.g_hi[2](0) = 1.0;
  bad.G[2].row(1) = bad.G[2].row(0);
  bad.g_lo[2](1) = bad.g_hi[2](1) = -1.0;
  bad.soft[2].assign(bad.soft[2].size(), 0);
  EXPECT_NE(warm.solve(bad, a), QpStatus::solved);
  OcpQpSolution c(first.dims);
  for (auto& z : a.z) z.setZero();
  ASSERT_EQ(warm.solve(next, a, QpStart::previous_moved_on), QpStatus::solved);
  ASSERT_EQ(RiccatiIpm(first.dims).solve(next, c), QpStatus::solved);
  EXPECT_EQ(a.iterations, c.iterations) << "after a failed solve the start is cold";
  // a band that is no band (below 1: an empty range for the multipliers) is refused, by name
  for (const double band : {0.5, 0.0, std::nan("")}) {
    OcpQpSettings bad_band;
    bad_band.warm_start_band = band;
    try {
      RiccatiIpm ipm(first.dims, bad_band);
      ADD_FAILURE() << "warm_start_band " << band << " accepted";
    } catch (const coop::Error& e) {
      EXPECT_NE(std::string(e.what()).find("warm_start_band"), std::string::npos) << e.what();
    }
  }
}

// Mehrotra's step length (OcpQpSettings::step_rule; the real-time iteration's) against the fixed fraction
// to the boundary, on random QPs with bounds, general and soft rows: the same solution. These
// are not where it pays (some stall at 1e-9 with either rule): RealTimeIteration.MehrotrasSteps... counts
// the iterations on the real-time iteration's own QPs.
TEST(RiccatiIpm, MehrotrasStepsGiveTheFixedFractionsSolution) {
  std::mt19937 rng(31);
  OcpQpSettings mehrotra;
  mehrotra.step_rule = QpStepRule::mehrotra;
  for (int trial = 0; trial < 12; ++trial) {
    const bool soft = trial % 3 == 2;
    const OcpQp qp = random_qp(rng, trial % 2 ? 6 : 12, trial % 2 ? 6 : 3, 4 + trial, 3, soft);
    OcpQpSolution a(qp.dims), b(qp.dims);
    ASSERT_EQ(RiccatiIpm(qp.dims, mehrotra).solve(qp, a), QpStatus::solved) << "trial " << trial << ": " << a.residuals.to_string();
    ASSERT_EQ(RiccatiIpm(qp.dims).solve(qp, b), QpStatus::solved) << "trial " << trial;
    double worst = 0.0;
    for (int k = 0; k <= qp.dims.horizon; ++k) worst = std::max(worst, (a.z[k] - b.z[k]).lpNorm<Eigen::Infinity>());
    // a stall (rounding holds the dual residual near 1e-9 with either rule: the best iterate returned) pins the
    // solution only as well as the QP's conditioning lets those residuals: the trials that stall are the
    // ill-conditioned ones, where the two rules' solutions lie 1e3 to 3e4 times the larger residual apart
    // (measured; at tolerance they agree to 1e-8)
    const auto at_tolerance = [](const OcpQpSolution& s) { return s.residuals.stationarity <= 1e-10 && s.residuals.complementarity <= 1e-10; };
    const auto residual = [](const OcpQpSolution& s) { return std::max(s.residuals.stationarity, s.residuals.complementarity); };
    const double stalled = 1e5 * std::max(residual(a), residual(b));
    EXPECT_LE(worst, at_tolerance(a) && at_tolerance(b) ? 1e-7 : std::max(1e-7, stalled))
        << "trial " << trial << ": " << a.residuals.to_string() << "; " << b.residuals.to_string();
  }
}

// An iteration whose affine (predictor) step alone ends the solve takes it without the corrector: its
// residuals, scaled by 1 - alpha, and the mean complementarity it leaves within the tolerances. One Newton
// solve fewer; the solution the fixed fraction's, every residual reported (computed) within the tolerances.
TEST(RiccatiIpm, AnAffineStepThatEndsTheSolveIsTakenWithoutTheCorrector) {
  std::mt19937 rng(31);
  OcpQpSettings mehrotra;
  mehrotra.step_rule = QpStepRule::mehrotra;
  int ended_by_the_affine_step = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const OcpQp qp = random_qp(rng, trial % 2 ? 6 : 12, trial % 2 ? 6 : 3, 4 + trial, 3, trial % 3 == 2);
    OcpQpSolution a(qp.dims), b(qp.dims);
    if (RiccatiIpm(qp.dims, mehrotra).solve(qp, a) != QpStatus::solved) continue;
    ASSERT_EQ(RiccatiIpm(qp.dims).solve(qp, b), QpStatus::solved) << "trial " << trial;
    // one or two solves an iteration (a predicted end the computed residuals refuse iterates on)
    ASSERT_GE(a.newton_solves, a.iterations) << "trial " << trial;
    ASSERT_LE(a.newton_solves, 2 * a.iterations) << "trial " << trial;
    const bool at_tolerance = a.residuals.stationarity <= 1e-10 && a.residuals.equality <= 1e-10 && a.residuals.inequality <= 1e-10 &&
                              a.residuals.complementarity <= 1e-10;
    if (a.newton_solves == 2 * a.iterations || !at_tolerance) continue;  // a stall (the best iterate): as above
    ++ended_by_the_affine_step;
    for (int k = 0; k <= qp.dims.horizon; ++k) EXPECT_LE((a.z[k] - b.z[k]).lpNorm<Eigen::Infinity>(), 1e-7) << "trial " << trial << ", stage " << k;
  }
  EXPECT_GE(ended_by_the_affine_step, 1);
}

// A solve that fails with Mehrotra's steps is made once more from its start with the fixed fraction: its
// iterations are both solves', its iterate the fixed fraction's alone.
TEST(RiccatiIpm, AFailedSolveIsMadeOnceMoreWithTheFixedFraction) {
  std::mt19937 rng(13);
  OcpQp qp = random_qp(rng, 3, 2, 3, 2, true);
  for (int k = 0; k <= 3; ++k) std::fill(qp.soft[k].begin(), qp.soft[k].end(), 0);  // contradictory
  OcpQpSettings mehrotra;
  mehrotra.step_rule = QpStepRule::mehrotra;
  OcpQpSolution a(qp.dims), b(qp.dims);
  const QpStatus with_retry = RiccatiIpm(qp.dims, mehrotra).solve(qp, a);
  EXPECT_NE(with_retry, QpStatus::solved);
  EXPECT_EQ(RiccatiIpm(qp.dims).solve(qp, b), with_retry);
  EXPECT_GT(a.iterations, b.iterations);
  for (int k = 0; k <= qp.dims.horizon; ++k) EXPECT_EQ(a.z[k], b.z[k]) << "stage " << k;
}

// Data that are not numbers (a NaN bound, gradient or dynamics offset) are never reported solved, with either
// step rule.
TEST(RiccatiIpm, NotANumberInTheDataIsNotReportedSolved) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const QpStepRule rule : {QpStepRule::mehrotra, QpStepRule::fraction_to_boundary})
    for (int where = 0; where < 4; ++where) {
      std::mt19937 rng(37);
      OcpQp qp = random_qp(rng, 6, 3, 5, 2, false);
      if (where == 0) qp.z_lo[2](1) = nan;
      if (where == 1) qp.h[3](0) = nan;
      if (where == 2) qp.b[1](2) = nan;
      if (where == 3) qp.g_hi[4](0) = nan;
      OcpQpSettings settings;
      settings.step_rule = rule;
      OcpQpSolution sol(qp.dims);
      EXPECT_NE(RiccatiIpm(qp.dims, settings).solve(qp, sol), QpStatus::solved) << "case " << where;
    }
}

// The recursion with P = D + U M U' (OcpQpDims::state_blocks: a team's block-arrow stages) against the dense
// one: the same solution, at a horizon where the rank passes its limit and P turns dense part-way.
TEST(RiccatiIpm, BlockArrowStagesGiveTheDenseSolution) {
  std::mt19937 rng(17);
  for (int horizon : {3, 12}) {
    const OcpQp qp = random_qp(rng, 24, 2, horizon, 8, false, 6);
    OcpQpDims blocked = qp.dims;
    blocked.state_blocks.assign(6, 4);
    OcpQp qb = qp;
    qb.dims = blocked;
    OcpQpSolution a(blocked), b(qp.dims);
    RiccatiIpm by_blocks(blocked), dense(qp.dims);
    ASSERT_EQ(by_blocks.solve(qb, a), QpStatus::solved) << a.residuals.to_string();
    ASSERT_EQ(dense.solve(qp, b), QpStatus::solved);
    EXPECT_EQ(a.iterations, b.iterations);
    for (int k = 0; k <= horizon; ++k) {
      EXPECT_LE((a.z[k] - b.z[k]).lpNorm<Eigen::Infinity>(), 1e-9) << "horizon " << horizon << ", stage " << k;
      if (k > 0) {
        EXPECT_LE((a.pi[k] - b.pi[k]).lpNorm<Eigen::Infinity>(), 1e-8) << "horizon " << horizon << ", stage " << k;
      }
    }
  }
}

TEST(RiccatiIpm, LongHorizonConverges) {
  std::mt19937 rng(5);
  const OcpQp qp = random_qp(rng, 6, 3, 40, 2, false);
  expect_same_as_ipopt(qp, 1e-6);
}

TEST(RiccatiIpm, ContradictoryHardRowsAreNotReportedSolved) {
  std::mt19937 rng(13);
  OcpQp qp = random_qp(rng, 3, 2, 3, 2, true);
  for (int k = 0; k <= 3; ++k) std::fill(qp.soft[k].begin(), qp.soft[k].end(), 0);
  OcpQpSolution sol(qp.dims);
  EXPECT_NE(RiccatiIpm(qp.dims).solve(qp, sol), QpStatus::solved);
  EXPECT_GT(sol.residuals.inequality + sol.residuals.complementarity, 1e-6) << sol.residuals.to_string();
}

TEST(RiccatiIpm, ReportsEachResidualOnItsOwn) {
  std::mt19937 rng(7);
  const OcpQp qp = random_qp(rng, 3, 2, 5, 2, false);
  OcpQpSolution sol(qp.dims);
  ASSERT_EQ(RiccatiIpm(qp.dims).solve(qp, sol), QpStatus::solved);
  EXPECT_LE(sol.residuals.stationarity, 1e-8);
  EXPECT_LE(sol.residuals.equality, 1e-8);
  EXPECT_LE(sol.residuals.inequality, 1e-8);
  EXPECT_LE(sol.residuals.complementarity, 1e-8);
  // cut short after two iterations: the residuals say how far it is, each of them
  OcpQpSettings short_of_it;
  short_of_it.max_iterations = 2;
  short_of_it.acceptable_tolerance = 0.0;
  OcpQpSolution cut(qp.dims);
  ASSERT_EQ(RiccatiIpm(qp.dims, short_of_it).solve(qp, cut), QpStatus::iteration_limit);
  EXPECT_GT(std::max({cut.residuals.stationarity, cut.residuals.equality, cut.residuals.inequality,
                      cut.residuals.complementarity}),
            1e-8);
  const std::string text = cut.residuals.to_string();
  for (const char* word : {"stationarity", "equalities", "inequalities", "complementarity"})
    EXPECT_NE(text.find(word), std::string::npos) << text;
}
