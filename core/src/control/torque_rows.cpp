#include "coop/control/torque_rows.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "coop/core/error.hpp"

namespace coop::control {

TorqueRows::TorqueRows(model::TorqueLaw law, model::TorqueInput input, Eigen::VectorXd torque_min, Eigen::VectorXd torque_max)
    : law_(std::move(law)), input_(input), torque_min_(std::move(torque_min)), torque_max_(std::move(torque_max)) {
  const int n = law_.agent().dof();
  if (torque_min_.size() != n || torque_max_.size() != n)
    throw Error("TorqueRows: the torque limits need " + std::to_string(n) + " entries each");
  for (int k = 0; k < n; ++k)
    if (!(torque_min_(k) < torque_max_(k))) throw Error("TorqueRows: torque_min[" + std::to_string(k) + "] is not below torque_max");
}

void TorqueRows::evaluate(const ocp::ConstVec& q, const ocp::ConstVec& qd, const ocp::ConstVec& u, Eigen::Ref<Eigen::VectorXd> tau,
                          Eigen::Ref<Eigen::MatrixXd> d_q, Eigen::Ref<Eigen::MatrixXd> d_qd, Eigen::Ref<Eigen::MatrixXd> d_u) const {
  const model::TorqueLaw::Affine a = law_.affine(input_, q, qd);
  tau = a.gain * u + a.offset;
  d_u = a.gain;
  // central differences, the step scaled to the coordinate (their error ~ step^2, rounding ~ eps / step)
  auto torque_at = [&](const Eigen::VectorXd& qq, const Eigen::VectorXd& qqd) {
    const model::TorqueLaw::Affine b = law_.affine(input_, qq, qqd);
    return Eigen::VectorXd(b.gain * u + b.offset);
  };
  Eigen::VectorXd qp = q, qdp = qd;
  for (int j = 0; j < q.size(); ++j) {
    const double step = 1e-6 * std::max(1.0, std::abs(q(j)));
    qp(j) = q(j) + step;
    const Eigen::VectorXd plus = torque_at(qp, qdp);
    qp(j) = q(j) - step;
    d_q.col(j) = (plus - torque_at(qp, qdp)) / (2.0 * step);
    qp(j) = q(j);
  }
  for (int j = 0; j < qd.size(); ++j) {
    const double step = 1e-6 * std::max(1.0, std::abs(qd(j)));
    qdp(j) = qd(j) + step;
    const Eigen::VectorXd plus = torque_at(qp, qdp);
    qdp(j) = qd(j) - step;
    d_qd.col(j) = (plus - torque_at(qp, qdp)) / (2.0 * step);
    qdp(j) = qd(j);
  }
}

}  // namespace coop::control
