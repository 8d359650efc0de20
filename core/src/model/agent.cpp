#include "coop/model/agent.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <sstream>

#include "coop/core/error.hpp"
#include "coop/model/dual2.hpp"
#include "coop/model/rotation.hpp"

namespace coop::model {
namespace {

constexpr double kGraspRotationTolerance = 1e-9;

// Suffix sums over the arm's "links" of f_j(s_j) and f_j'(s_j), j >= k, for the local point
// r = tip^B + Rx(s_m) t in the base's y-z plane. Every term has f'' = -f, so second derivatives need no
// sums of their own: d^2 r / da_k da_l = -(value suffix at max(k, l)).
struct ArmSums {
  // index k = 0 .. m-1 (joint k+1); entries for the y and z components of r
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, Dual2::kMaxInputs, 1> y0, y1, z0, z1;
};

ArmSums arm_sums(const std::vector<double>& l, const Eigen::Vector3d& t, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int m = static_cast<int>(l.size());
  ArmSums sums;
  sums.y0.resize(m);
  sums.y1.resize(m);
  sums.z0.resize(m);
  sums.z1.resize(m);
  double s_m = 0.0;
  for (int j = 0; j < m; ++j) s_m += q(kBaseDof + j);
  const double cm = std::cos(s_m), sm = std::sin(s_m);
  // the grasp's share, at s_m
  double y0 = t.y() * cm - t.z() * sm, y1 = -t.y() * sm - t.z() * cm;
  double z0 = t.y() * sm + t.z() * cm, z1 = t.y() * cm - t.z() * sm;
  double s = s_m;
  for (int j = m - 1; j >= 0; --j) {
    const double c = std::cos(s), sn = std::sin(s);
    y0 += -l[j] * sn;
    y1 += -l[j] * c;
    z0 += l[j] * c;
    z1 += -l[j] * sn;
    sums.y0(j) = y0;
    sums.y1(j) = y1;
    sums.z0(j) = z0;
    sums.z1(j) = z1;
    s -= q(kBaseDof + j);
  }
  return sums;
}

template <class Scalar>
Scalar det3(const Scalar g[3][3]) {
  return g[0][0] * (g[1][1] * g[2][2] - g[1][2] * g[2][1]) - g[0][1] * (g[1][0] * g[2][2] - g[1][2] * g[2][0]) +
         g[0][2] * (g[1][0] * g[2][1] - g[1][1] * g[2][0]);
}

}  // namespace

AgentModel::AgentModel(std::vector<double> link_lengths_m, Grasp grasp)
    : link_lengths_m_(std::move(link_lengths_m)), grasp_(std::move(grasp)) {
  if (link_lengths_m_.empty()) throw Error("AgentModel: the arm needs at least one link, got none");
  if (dof() > Dual2::kMaxInputs)
    throw Error("AgentModel: " + std::to_string(links()) + " links exceed the supported maximum of " +
                std::to_string(Dual2::kMaxInputs - kBaseDof));
  for (std::size_t j = 0; j < link_lengths_m_.size(); ++j) {
    const double l = link_lengths_m_[j];
    if (!std::isfinite(l) || l <= 0.0) {
      std::ostringstream msg;
      msg << "AgentModel: link " << j + 1 << " length " << l << " m must be finite and positive";
      throw Error(msg.str());
    }
  }
  if (!grasp_.translation_m.allFinite()) throw Error("AgentModel: grasp translation is not finite");
  const Eigen::Matrix3d& r = grasp_.rotation;
  if (!r.allFinite() || (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6)
    throw Error("AgentModel: grasp rotation is not a rotation matrix");
  // R_g = Rz(gamma) Rx(alpha), gamma in {0, pi}  <=>  R_g e_x = +-e_x
  if (std::abs(std::abs(r(0, 0)) - 1.0) > kGraspRotationTolerance) {
    std::ostringstream msg;
    msg << "AgentModel: grasp rotation must be Rz(0 or pi) Rx(roll) so that the object's pitch stays 0 for an "
           "arm in the base's y-z plane; its x axis maps to ["
        << r(0, 0) << ", " << r(1, 0) << ", " << r(2, 0) << "]";
    throw Error(msg.str());
  }
  roll_sign_ = r(0, 0) > 0 ? 1.0 : -1.0;
  grasp_yaw_rad_ = roll_sign_ > 0 ? 0.0 : M_PI;
  grasp_roll_rad_ = std::atan2(r(2, 1), roll_sign_ * r(1, 1));
}

void AgentModel::align_angles(const Pose5& reference, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const Pose5 pose = object_pose(q);
  grasp_roll_rad_ += reference(3) - pose(3) - wrap_angle(reference(3) - pose(3));
  grasp_yaw_rad_ += reference(4) - pose(4) - wrap_angle(reference(4) - pose(4));
}

void AgentModel::check_state(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  if (q.size() != dof())
    throw Error("AgentModel: state has " + std::to_string(q.size()) + " entries, expected n = " +
                std::to_string(dof()));
}

Pose5 AgentModel::object_pose(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_state(q);
  const ArmSums a = arm_sums(link_lengths_m_, grasp_.translation_m, q);
  const double psi = q(2), c = std::cos(psi), s = std::sin(psi);
  const double rx = grasp_.translation_m.x(), ry = a.y0(0), rz = a.z0(0);
  double s_m = q.tail(links()).sum();
  Pose5 pose;
  pose << q(0) + c * rx - s * ry, q(1) + s * rx + c * ry, rz, roll_sign_ * s_m + grasp_roll_rad_, psi + grasp_yaw_rad_;
  return pose;
}

void AgentModel::object_pose_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q,
                                      Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  check_state(q);
  if (jacobian.rows() != kPoseDim || jacobian.cols() != dof())
    throw Error("AgentModel::object_pose_jacobian: output must be 5 x " + std::to_string(dof()));
  Eigen::Matrix<double, kPoseDim, Eigen::Dynamic, 0, kPoseDim, Dual2::kMaxInputs> j(kPoseDim, dof());
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, Dual2::kMaxInputs, 1> qv = q;
  object_pose_jacobian_generic(qv.data(), j.data());
  jacobian = j;
}

void AgentModel::object_pose_hessian(const Eigen::Ref<const Eigen::VectorXd>& q, const Pose5& w,
                                     Eigen::Ref<Eigen::MatrixXd> hessian) const {
  check_state(q);
  if (hessian.rows() != dof() || hessian.cols() != dof())
    throw Error("AgentModel::object_pose_hessian: output must be n x n, n = " + std::to_string(dof()));
  const ArmSums a = arm_sums(link_lengths_m_, grasp_.translation_m, q);
  const double psi = q(2), c = std::cos(psi), s = std::sin(psi);
  const double rx = grasp_.translation_m.x(), ry = a.y0(0);
  hessian.setZero();
  // psi-psi: from p_x and p_y
  hessian(2, 2) = w(0) * (-c * rx + s * ry) + w(1) * (-s * rx - c * ry);
  for (int k = 0; k < links(); ++k) {
    const int ik = kBaseDof + k;
    const double psi_a = w(0) * (-c * a.y1(k)) + w(1) * (-s * a.y1(k));
    hessian(2, ik) = psi_a;
    hessian(ik, 2) = psi_a;
    for (int l = k; l < links(); ++l) {  // max(k, l) = l
      const int il = kBaseDof + l;
      const double v = w(0) * (s * a.y0(l)) + w(1) * (-c * a.y0(l)) + w(2) * (-a.z0(l));
      hessian(ik, il) = v;
      hessian(il, ik) = v;
    }
  }
}

void AgentModel::object_pose_jacobian_rate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                                           Eigen::Ref<Eigen::MatrixXd> rate) const {
  check_state(qd);
  const int n = dof();
  if (rate.rows() != kPoseDim || rate.cols() != n) throw Error("AgentModel::object_pose_jacobian_rate: output must be 5 x n");
  rate.setZero();  // roll and yaw are linear in q
  Eigen::MatrixXd h(n, n);
  for (int c = 0; c < 3; ++c) {
    object_pose_hessian(q, Pose5::Unit(c), h);
    rate.row(c) = (h * qd).transpose();
  }
}

Pose5 AgentModel::object_pose_acceleration_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const {
  Eigen::MatrixXd rate(kPoseDim, dof());
  object_pose_jacobian_rate(q, qd, rate);
  return rate * qd;
}

Eigen::Vector3d AgentModel::end_effector_position(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_state(q);
  double y = 0.0, z = 0.0, s = 0.0;
  for (int j = 0; j < links(); ++j) {
    s += q(kBaseDof + j);
    y -= link_lengths_m_[j] * std::sin(s);
    z += link_lengths_m_[j] * std::cos(s);
  }
  return Eigen::Vector3d(q(0), q(1), 0.0) + rot_z(q(2)) * Eigen::Vector3d(0.0, y, z);
}

Eigen::Matrix3d AgentModel::end_effector_rotation(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_state(q);
  return rot_z(q(2)) * rot_x(q.tail(links()).sum());
}

Eigen::Matrix3d AgentModel::object_rotation(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  return end_effector_rotation(q) * grasp_.rotation;
}

template <class Scalar>
Scalar AgentModel::arm_gram_determinant(const Scalar* a) const {
  using std::cos;
  using std::sin;
  const int m = links();
  const Scalar zero = zero_like(a[0]);
  // Columns of Ja: [-sum_{j>=k} l_j cos s_j, -sum_{j>=k} l_j sin s_j, 1]
  std::array<Scalar, Dual2::kMaxInputs> cumulative, col_y, col_z;
  Scalar s = zero;
  for (int j = 0; j < m; ++j) {
    s += a[j];
    cumulative[j] = s;
  }
  Scalar sum_y = zero, sum_z = zero;
  for (int j = m - 1; j >= 0; --j) {
    sum_y -= link_lengths_m_[j] * cos(cumulative[j]);
    sum_z -= link_lengths_m_[j] * sin(cumulative[j]);
    col_y[j] = sum_y;
    col_z[j] = sum_z;
  }
  if (m >= 3) {
    Scalar g[3][3] = {{zero, zero, zero}, {zero, zero, zero}, {zero, zero, zero}};
    for (int k = 0; k < m; ++k) {
      const Scalar col[3] = {col_y[k], col_z[k], zero + 1.0};
      for (int r = 0; r < 3; ++r)
        for (int c = r; c < 3; ++c) g[r][c] += col[r] * col[c];
    }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < r; ++c) g[r][c] = g[c][r];
    return det3(g);
  }
  auto dot = [&](int i, int j) { return col_y[i] * col_y[j] + col_z[i] * col_z[j] + 1.0; };
  if (m == 1) return dot(0, 0);
  return dot(0, 0) * dot(1, 1) - dot(0, 1) * dot(0, 1);
}

double AgentModel::arm_manipulability(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  check_state(q);
  return arm_gram_determinant<double>(q.data() + kBaseDof);
}

void AgentModel::arm_manipulability_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                Eigen::Ref<Eigen::VectorXd> gradient,
                                                Eigen::Ref<Eigen::MatrixXd> hessian) const {
  check_state(q);
  const int n = dof();
  if (gradient.size() != n || hessian.rows() != n || hessian.cols() != n)
    throw Error("AgentModel::arm_manipulability_derivatives: outputs must be n and n x n, n = " + std::to_string(n));
  std::array<Dual2, Dual2::kMaxInputs> a;
  for (int j = 0; j < links(); ++j) a[j] = Dual2::variable(q(kBaseDof + j), kBaseDof + j, n);
  const Dual2 w = arm_gram_determinant<Dual2>(a.data());
  gradient = w.gradient();
  hessian = w.hessian();
}

namespace {
double margin_scale(const std::vector<double>& l) { return l.size() >= 2 ? l[0] * l[1] : l[0] * l[0]; }
}  // namespace

double AgentModel::singularity_margin(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  return std::sqrt(std::max(0.0, arm_manipulability(q))) / margin_scale(link_lengths_m_);
}

double AgentModel::manipulability_for_margin(double margin) const {
  const double w = margin * margin_scale(link_lengths_m_);
  return w * w;
}

double AgentModel::agent_manipulability(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  Eigen::MatrixXd j(kPoseDim, dof());
  object_pose_jacobian(q, j);
  if (dof() >= kPoseDim) return (j * j.transpose()).determinant();
  return (j.transpose() * j).determinant();
}

Eigen::MatrixXd weighted_pseudo_inverse(const Eigen::MatrixXd& jacobian, const Eigen::MatrixXd& weight) {
  const auto n = jacobian.cols();
  if (weight.rows() != n || weight.cols() != n)
    throw Error("weighted_pseudo_inverse: W must be " + std::to_string(n) + " x " + std::to_string(n));
  const Eigen::MatrixXd w_inv_jt = weight.ldlt().solve(jacobian.transpose());
  const Eigen::MatrixXd gram = jacobian * w_inv_jt;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(gram);
  if (!lu.isInvertible() || std::abs(lu.determinant()) < 1e-14 * std::max(1.0, gram.norm()))
    throw Error("weighted_pseudo_inverse: J W^-1 J^T is singular (det " + std::to_string(lu.determinant()) +
                "): the Jacobian has lost rank");
  return w_inv_jt * lu.inverse();
}

}  // namespace coop::model
