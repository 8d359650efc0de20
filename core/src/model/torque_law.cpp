#include "coop/model/torque_law.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "coop/core/error.hpp"

namespace coop::model {

TorqueLaw::TorqueLaw(AgentDynamics agent, ObjectDynamics object, double share, double null_space_gain)
    : agent_(std::move(agent)), object_(std::move(object)), share_(share), null_space_gain_(null_space_gain) {
  if (!(std::isfinite(share_) && share_ >= 0.0 && share_ <= 1.0)) throw Error("torque law: the load share must be in [0, 1]");
  if (!(std::isfinite(null_space_gain_) && null_space_gain_ >= 0.0)) throw Error("torque law: the null-space gain must be >= 0 1/s");
}

TorqueLaw::Affine TorqueLaw::affine(TorqueInput input, const Eigen::Ref<const Eigen::VectorXd>& q,
                                    const Eigen::Ref<const Eigen::VectorXd>& qd) const {
  const int n = agent_.dof();
  AgentTerms t;
  agent_.terms(q, qd, t);
  const Pose5 v = t.jacobian * qd;
  const Pose5 pose = agent_.kinematics().object_pose(q);
  const auto m_o = object_.mass_matrix(pose);
  const Pose5 h_o = object_.bias_force(pose, v);
  // tau = B q'' + h + c J^T (M_o a + h_o), with q'' = Q u + q0 and a = A u + a0
  Eigen::MatrixXd qdd_gain, acc_gain;
  Eigen::VectorXd qdd_offset;
  Pose5 acc_offset;
  if (input == TorqueInput::object_acceleration) {
    const Eigen::Matrix<double, kPoseDim, kPoseDim> jjt = t.jacobian * t.jacobian.transpose();
    const Eigen::LDLT<Eigen::Matrix<double, kPoseDim, kPoseDim>> f(jjt);
    const Eigen::MatrixXd pinv = t.jacobian.transpose() * f.solve(Eigen::Matrix<double, kPoseDim, kPoseDim>::Identity());
    const Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(n, n) - pinv * t.jacobian;
    Eigen::MatrixXd rate(kPoseDim, n);
    agent_.kinematics().object_pose_jacobian_rate(q, qd, rate);
    qdd_gain = pinv;
    qdd_offset = -pinv * t.jacobian_rate_velocity + projector * (rate.transpose() * f.solve(v)) - null_space_gain_ * (projector * qd);
    acc_gain = Eigen::MatrixXd::Identity(kPoseDim, kPoseDim);
    acc_offset.setZero();
  } else {
    qdd_gain = Eigen::MatrixXd::Identity(n, n);
    qdd_offset = Eigen::VectorXd::Zero(n);
    acc_gain = t.jacobian;
    acc_offset = t.jacobian_rate_velocity;
  }
  Affine a;
  const Eigen::MatrixXd load = share_ * t.jacobian.transpose() * m_o;  // c J^T M_o
  a.gain = t.mass * qdd_gain + load * acc_gain;
  a.offset = t.mass * qdd_offset + t.bias + load * acc_offset + share_ * t.jacobian.transpose() * h_o;
  return a;
}

Eigen::VectorXd TorqueLaw::torque(TorqueInput input, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                                  const Eigen::Ref<const Eigen::VectorXd>& u) const {
  const int expected = input == TorqueInput::object_acceleration ? kPoseDim : agent_.dof();
  if (u.size() != expected)
    throw Error("torque law: " + std::to_string(u.size()) + " inputs, expected " + std::to_string(expected));
  const Affine a = affine(input, q, qd);
  return a.gain * u + a.offset;
}

Eigen::VectorXd TorqueLaw::torque(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                                  const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& z) const {
  const int n = agent_.dof();
  if (z.size() != n) throw Error("torque law: a self-motion of " + std::to_string(z.size()) + " entries, expected " + std::to_string(n));
  Eigen::MatrixXd j(kPoseDim, n);
  agent_.kinematics().object_pose_jacobian(q, j);
  const Eigen::MatrixXd pinv = j.transpose() * (j * j.transpose()).ldlt().solve(Eigen::Matrix<double, kPoseDim, kPoseDim>::Identity());
  const Eigen::VectorXd self = z - pinv * (j * z);  // Pi z
  return torque(TorqueInput::object_acceleration, q, qd, u) + agent_.mass_matrix(q) * self;
}

}  // namespace coop::model
