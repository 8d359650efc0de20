#pragma once
// The robots' torque limits as rows of the dynamic OCPs (docs/dynamics.md, "The OCPs"; `controller.torque_rows`):
//   tau_min <= tau(q, q', u) <= tau_max,   tau = the agent's torque law (model/torque_law.hpp), controller's parameters
// at every stage k < N (u_k is applied through the law). The thesis' bound on |u| through the singular values of J
// (3.13, 3.58) is only necessary, and a sufficient one is conservative; these rows are the torques themselves.
// tau is affine in u for a given state, so d tau / du is the law's gain (exact); its derivatives in q and q' are
// central differences of the law (relative accuracy ~1e-9), and the rows' curvature is left out of the
// Lagrangian's Hessian (a Gauss-Newton treatment of these rows). The law's matrices are allocated per
// evaluation: a run with torque rows is outside the no-allocation guarantee of the real-time step.
#include <Eigen/Core>

#include "coop/model/torque_law.hpp"
#include "coop/ocp/stage_problem.hpp"

namespace coop::control {

class TorqueRows {
 public:
  /// Throws coop::Error when the limits do not have n entries each or are not ordered.
  TorqueRows(model::TorqueLaw law, model::TorqueInput input, Eigen::VectorXd torque_min, Eigen::VectorXd torque_max);
  int rows() const { return static_cast<int>(torque_min_.size()); }
  const Eigen::VectorXd& torque_min() const { return torque_min_; }
  const Eigen::VectorXd& torque_max() const { return torque_max_; }
  /// tau at (q, q', u) and its Jacobians (n x n, n x n, n x dim u).
  void evaluate(const ocp::ConstVec& q, const ocp::ConstVec& qd, const ocp::ConstVec& u, Eigen::Ref<Eigen::VectorXd> tau,
                Eigen::Ref<Eigen::MatrixXd> d_q, Eigen::Ref<Eigen::MatrixXd> d_qd, Eigen::Ref<Eigen::MatrixXd> d_u) const;

 private:
  model::TorqueLaw law_;
  model::TorqueInput input_;
  Eigen::VectorXd torque_min_, torque_max_;
};

}  // namespace coop::control
