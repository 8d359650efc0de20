#pragma once
// A terminal cost from the discrete algebraic Riccati equation (DARE) of the problem's linearization at its
// goal: l_N(x) = |x - x_des|^2_W with W the infinite-horizon cost-to-go of the LQR problem
//   x+ = A x + B u,  sum_k |x_k|^2_Q + |u_k|^2_R,   A = dF/dx, B = dF/du at (x_des, u = 0),
// so the horizon's tail is charged what the rest of the motion costs near the goal (the standard stabilizing
// choice of MPC texts and acados' examples). The CNMPC's pair (A, B) is not stabilizable: its input is the
// object's twist, and the arms' self-motion (and, kinematically, any state the grasp would not allow) is out
// of the input's reach with eigenvalue 1. The DARE is therefore solved on the reachable subspace
// span{B, AB, A^2 B, ...} (orthonormal basis T, invariant under A), and the directions no input reaches keep
// the problem's diagonal P projected onto them:
//   W = T P_r T' + (I - T T') diag(P) (I - T T').
// docs/ocp.md ("Terminal cost") has what it does to the time to converge.
#include <Eigen/Core>

#include "coop/ocp/stage_problem.hpp"

namespace coop::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// The stabilizing solution P of P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA, by the structure-preserving doubling
/// algorithm (quadratic convergence). Needs R > 0, (A, B) stabilizable and (A, Q) detectable; throws an Error
/// naming what is wrong when there is no stabilizing solution.
MatrixXd solve_discrete_riccati(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R);

/// An orthonormal basis of span{B, AB, A^2 B, ...} (the states the input reaches from 0), columns of the result.
MatrixXd reachable_subspace(const MatrixXd& A, const MatrixXd& B);

/// W for `problem` at `goal_state` (stage 0's dynamics linearized at (goal_state, 0)) with the stage weights
/// diag(Q), diag(R) and, off the reachable subspace, diag(P). Every R entry must be > 0.
MatrixXd riccati_terminal_weight(const ocp::StageProblem& problem, const VectorXd& goal_state, const VectorXd& Q,
                                 const VectorXd& R, const VectorXd& P);

/// Checks a terminal weight for a state of nx entries: nx square, finite, symmetric; throws an Error naming
/// `who` otherwise. An empty matrix passes (diag(P) is used).
void check_terminal_weight(const MatrixXd& W, int nx, const char* who);

/// |x - goal|^2_W, and its gradient 2 W (x - goal) into `grad` (nx entries), without allocating.
double terminal_weight_cost(const MatrixXd& W, const ocp::ConstVec& x, const VectorXd& goal, Eigen::Ref<VectorXd> grad);

}  // namespace coop::control
