#pragma once
// One mobile manipulator: a planar mecanum base (x, y, yaw) carrying an arm of m >= 1 revolute links in the
// base's y-z plane (joints turn about the base's x axis), holding the object through a constant grasp.
//
// q = [xB, yB, psiB, a1 .. am] (m, m, rad, rad...), n = 3 + m. With s_j = a1 + .. + aj (model.md):
//   tip^B = [0, -sum l_j sin s_j, sum l_j cos s_j]
//   p_E   = [xB, yB, 0] + Rz(psiB) tip^B,      R_E = Rz(psiB) Rx(s_m)
//   p_o   = p_E + R_E t,                       R_o = R_E R_g        (t, R_g: the grasp, E -> O)
// The object pose an agent can move is 5-D, k(q) = [x, y, z, roll, yaw] (pitch is structurally 0), which
// restricts the grasp rotation to R_g = Rz(gamma) Rx(alpha) with gamma in {0, pi}; then
//   roll = sigma s_m + alpha, yaw = psiB + gamma, sigma = cos(gamma) = +-1.
// The constructor refuses any other grasp rotation with an Error naming it.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <vector>

#include "coop/model/dual2.hpp"

namespace coop::model {

constexpr int kPoseDim = 5;                           ///< [x, y, z, roll, yaw]
constexpr int kBaseDof = 3;                           ///< [xB, yB, psiB]
/// q's first kBasePositions entries (xB, yB) are positions (m), the rest angles (rad): psiB and the joints
constexpr int kBasePositions = 2;
using Pose5 = Eigen::Matrix<double, kPoseDim, 1>;     ///< m, m, m, rad, rad
using PoseJacobian = Eigen::Matrix<double, kPoseDim, Eigen::Dynamic>;

/// The constant transform from the end-effector frame E to the object's centre frame O.
struct Grasp {
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();  ///< t, in E
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   ///< R_g
};

class AgentModel {
 public:
  /// Throws coop::Error for no links, a non-positive or non-finite link length, or a grasp rotation that
  /// does not keep the object's pitch structurally zero.
  AgentModel(std::vector<double> link_lengths_m, Grasp grasp);

  int links() const { return static_cast<int>(link_lengths_m_.size()); }
  int dof() const { return kBaseDof + links(); }
  const std::vector<double>& link_lengths_m() const { return link_lengths_m_; }
  const Grasp& grasp() const { return grasp_; }

  /// k(q): the object pose this agent's state implies.
  Pose5 object_pose(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// J = dk/dq, 5 x n. `jacobian` must be 5 x n.
  void object_pose_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> jacobian) const;
  /// sum_c weights(c) d^2 k_c / dq^2 (the pose's contribution to a Lagrangian Hessian), n x n, overwritten.
  void object_pose_hessian(const Eigen::Ref<const Eigen::VectorXd>& q, const Pose5& weights,
                           Eigen::Ref<Eigen::MatrixXd> hessian) const;

  /// J' = dJ/dt along q' (5 x n, overwritten): row c is q'^T d^2 k_c / dq^2.
  void object_pose_jacobian_rate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                                 Eigen::Ref<Eigen::MatrixXd> rate) const;
  /// J'(q, q') q' = [q'^T (d^2 k_c / dq^2) q']_c: the pose acceleration at q'' = 0 (the grasp's
  /// acceleration-level constraint J q'' + J' q' = x_o'').
  Pose5 object_pose_acceleration_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const;

  Eigen::Vector3d end_effector_position(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  Eigen::Matrix3d end_effector_rotation(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  Eigen::Matrix3d object_rotation(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// The arm's manipulability: the Gram determinant of the arm Jacobian d(tip_y, tip_z, s_m)/d(a), i.e.
  /// det(Ja Ja^T) for m >= 3 and det(Ja^T Ja) for m < 3. For m = 3 it is (l1 l2 sin a2)^2; it is zero
  /// exactly at the arm's singularities. The grasp does not change it (a row operation on Ja).
  double arm_manipulability(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// Its gradient (n) and Hessian (n x n), exact (second-order forward AD).
  void arm_manipulability_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> gradient,
                                      Eigen::Ref<Eigen::MatrixXd> hessian) const;

  /// sqrt(arm_manipulability) / (l1 l2) (l1^2 with one link): for the thesis' arm exactly |sin a2|, so 0 at
  /// the singularity and 1 at a right-angled elbow. The scale used by `singularity_margin` in scenarios.
  double singularity_margin(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The manipulability that a margin corresponds to: (margin * scale)^2.
  double manipulability_for_margin(double margin) const;

  /// The thesis' (2.55) measure on the whole agent: det(J J^T) of the 5 x n pose Jacobian (det(J^T J) when
  /// n < 5). The base's own y motion makes up for the arm, so this does NOT vanish at a2 = 0: use
  /// arm_manipulability for singularity avoidance (see docs/model.md).
  double agent_manipulability(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// J for any scalar type (double, Dual2T): q has n entries, `jac` is 5 x n column-major. No checks: the
  /// callers size their arrays from dof().
  template <class S>
  void object_pose_jacobian_generic(const S* q, S* jac) const;

  /// Roll and yaw are unwrapped angles, defined up to 2 pi by the grasp: shifts this agent's branch so that
  /// object_pose(q)'s roll and yaw lie within pi of `reference`'s (a teammate's pose of the same object).
  void align_angles(const Pose5& reference, const Eigen::Ref<const Eigen::VectorXd>& q);

  /// Throws coop::Error naming the size when q has not n entries.
  void check_state(const Eigen::Ref<const Eigen::VectorXd>& q) const;

 private:
  template <class Scalar>
  Scalar arm_gram_determinant(const Scalar* joint_angles_rad) const;

  std::vector<double> link_lengths_m_;
  Grasp grasp_;
  double grasp_roll_rad_ = 0.0;  ///< alpha
  double grasp_yaw_rad_ = 0.0;   ///< gamma, 0 or pi
  double roll_sign_ = 1.0;       ///< sigma
};

template <class S>
void AgentModel::object_pose_jacobian_generic(const S* q, S* jac) const {
  using std::cos;
  using std::sin;
  const int m = links(), n = dof();
  const S zero = zero_like(q[0]);
  for (int i = 0; i < kPoseDim * n; ++i) jac[i] = zero;
  auto at = [&](int r, int c) -> S& { return jac[c * kPoseDim + r]; };
  S s_m = zero;
  for (int j = 0; j < m; ++j) s_m += q[kBaseDof + j];
  const S cm = cos(s_m), sm = sin(s_m);
  const Eigen::Vector3d& t = grasp_.translation_m;
  // r = tip + Rx(s_m) t in the base's y-z plane: value (y0) and suffix sums of derivatives (y1, z1)
  S y0 = t.y() * cm - t.z() * sm, y1 = -t.y() * sm - t.z() * cm, z1 = t.y() * cm - t.z() * sm;
  std::array<S, Dual2::kMaxInputs> col_y, col_z;
  S s = s_m;
  for (int j = m - 1; j >= 0; --j) {
    const S c = cos(s), sn = sin(s);
    y0 -= link_lengths_m_[j] * sn;
    y1 -= link_lengths_m_[j] * c;
    z1 -= link_lengths_m_[j] * sn;
    col_y[j] = y1;
    col_z[j] = z1;
    s -= q[kBaseDof + j];
  }
  const S cp = cos(q[2]), sp = sin(q[2]);
  const double rx = t.x();
  at(0, 0) = zero + 1.0;
  at(1, 1) = zero + 1.0;
  at(0, 2) = -(sp * rx) - cp * y0;
  at(1, 2) = cp * rx - sp * y0;
  at(4, 2) = zero + 1.0;
  for (int k = 0; k < m; ++k) {
    at(0, kBaseDof + k) = -(sp * col_y[k]);
    at(1, kBaseDof + k) = cp * col_y[k];
    at(2, kBaseDof + k) = col_z[k];
    at(3, kBaseDof + k) = zero + roll_sign_;
  }
}

/// Weighted pseudo-inverse J^+ = W^-1 J^T (J W^-1 J^T)^-1 (thesis 2.26-2.27) of a full-row-rank J; W is
/// symmetric positive definite, n x n. Throws coop::Error when J W^-1 J^T is singular.
Eigen::MatrixXd weighted_pseudo_inverse(const Eigen::MatrixXd& jacobian, const Eigen::MatrixXd& weight);

}  // namespace coop::model
