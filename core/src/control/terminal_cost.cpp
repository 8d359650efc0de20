#include "coop/control/terminal_cost.hpp"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "coop/core/error.hpp"

namespace coop::control {

MatrixXd solve_discrete_riccati(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != B.cols() || R.cols() != B.cols())
    throw Error("Riccati equation: A must be n x n, B n x m, Q n x n and R m x m (n = " + std::to_string(n) + ")");
  if (n == 0) return MatrixXd(0, 0);
  const Eigen::LLT<MatrixXd> r_factor(R);
  if (r_factor.info() != Eigen::Success) throw Error("Riccati equation: R must be positive definite (every R entry > 0)");
  // SDA (Chu, Fan, Lin 2005): A_0 = A, G_0 = B R^-1 B', H_0 = Q;
  //   A+ = A (I + G H)^-1 A,  G+ = G + A (I + G H)^-1 G A',  H+ = H + A' H (I + G H)^-1 A;  H -> P
  MatrixXd a = A, g = B * r_factor.solve(B.transpose()), h = Q;
  const MatrixXd eye = MatrixXd::Identity(n, n);
  for (int iteration = 0; iteration < 100; ++iteration) {
    const Eigen::PartialPivLU<MatrixXd> w(eye + g * h);
    const MatrixXd wa = w.solve(a), wg = w.solve(g);
    const MatrixXd h_next = h + a.transpose() * h * wa;
    const double change = (h_next - h).norm(), scale = h_next.norm();
    g = g + a * wg * a.transpose();
    a = a * wa;
    h = 0.5 * (h_next + h_next.transpose());
    if (!h.allFinite() || !a.allFinite()) break;
    // A_k = (A - B K)^(2^k) -> 0 exactly when the solution stabilizes; H settles first where it does not
    if (change <= 1e-13 * std::max(1.0, scale) && a.norm() <= 1e-9) {
      const MatrixXd pb = h * B;
      const MatrixXd residual = A.transpose() * h * A - h + Q -
                                A.transpose() * pb * (R + B.transpose() * pb).ldlt().solve(pb.transpose() * A);
      if (residual.norm() <= 1e-9 * std::max(1.0, h.norm())) return h;
      break;
    }
  }
  throw Error("Riccati equation: the doubling iteration found no stabilizing solution (is (A, B) stabilizable and "
              "every state the cost ignores stable?)");
}

MatrixXd reachable_subspace(const MatrixXd& A, const MatrixXd& B) {
  const Eigen::Index n = A.rows();
  const double tol = 1e-10 * std::max(1.0, B.norm());
  MatrixXd basis(n, 0);
  MatrixXd frontier = B;  // the newest Krylov block
  while (frontier.cols() > 0 && basis.cols() < n) {
    MatrixXd added(n, 0);
    for (Eigen::Index c = 0; c < frontier.cols(); ++c) {
      VectorXd v = frontier.col(c);
      for (int pass = 0; pass < 2; ++pass) {  // Gram-Schmidt twice: orthogonal to working precision
        v -= basis * (basis.transpose() * v);
        v -= added * (added.transpose() * v);
      }
      if (v.norm() <= tol) continue;
      added.conservativeResize(n, added.cols() + 1);
      added.col(added.cols() - 1) = v.normalized();
    }
    basis.conservativeResize(n, basis.cols() + added.cols());
    basis.rightCols(added.cols()) = added;
    frontier = A * added;
  }
  return basis;
}

MatrixXd riccati_terminal_weight(const ocp::StageProblem& problem, const VectorXd& goal_state, const VectorXd& Q,
                                 const VectorXd& R, const VectorXd& P) {
  const int nx = problem.state_dim(), nu = problem.input_dim();
  if (goal_state.size() != nx || Q.size() != nx || P.size() != nx || R.size() != nu)
    throw Error("Riccati terminal cost: the goal state, Q and P need " + std::to_string(nx) + " entries and R " + std::to_string(nu));
  if ((R.array() <= 0.0).any()) throw Error("Riccati terminal cost: every R entry must be > 0 (the LQR's input weight)");
  auto data = problem.make_data(0);
  ocp::StageValues values = ocp::StageValues::sized(nx, nu, problem.constraint_dim(0), false);
  const VectorXd u = VectorXd::Zero(nu);
  problem.evaluate(0, goal_state, u, *data, values);
  const MatrixXd T = reachable_subspace(values.next_x, values.next_u);
  const MatrixXd Qd = Q.asDiagonal();
  const MatrixXd Pr = solve_discrete_riccati(T.transpose() * values.next_x * T, T.transpose() * values.next_u,
                                             T.transpose() * Qd * T, MatrixXd(R.asDiagonal()));
  const MatrixXd off = MatrixXd::Identity(nx, nx) - T * T.transpose();
  MatrixXd W = T * Pr * T.transpose() + off * P.asDiagonal() * off;
  return 0.5 * (W + W.transpose());
}

void check_terminal_weight(const MatrixXd& W, int nx, const char* who) {
  if (W.size() == 0) return;
  if (W.rows() != nx || W.cols() != nx)
    throw Error(std::string(who) + ": the terminal weight must be " + std::to_string(nx) + " x " + std::to_string(nx));
  if (!W.allFinite()) throw Error(std::string(who) + ": the terminal weight is not finite");
  if ((W - W.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, W.cwiseAbs().maxCoeff()))
    throw Error(std::string(who) + ": the terminal weight is not symmetric");
}

double terminal_weight_cost(const MatrixXd& W, const ocp::ConstVec& x, const VectorXd& goal, Eigen::Ref<VectorXd> grad) {
  const Eigen::Index n = W.rows();
  double cost = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double wi = 0.0;  // (W e)_i
    for (Eigen::Index j = 0; j < n; ++j) wi += W(i, j) * (x(j) - goal(j));
    grad(i) = 2.0 * wi;
    cost += (x(i) - goal(i)) * wi;
  }
  return cost;
}

}  // namespace coop::control
