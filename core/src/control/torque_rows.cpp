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
  // central differences in each coordinate of q, then of q', the step scaled to the coordinate (their error
  // ~ step^2, rounding ~ eps / step)
  Eigen::VectorXd qp = q, qdp = qd;
  auto differentiate = [&](Eigen::VectorXd& point, const ocp::ConstVec& at, Eigen::Ref<Eigen::MatrixXd> jacobian) {
    for (int j = 0; j < at.size(); ++j) {
      const double step = 1e-6 * std::max(1.0, std::abs(at(j)));
      point(j) = at(j) + step;
      const model::TorqueLaw::Affine plus = law_.affine(input_, qp, qdp);
      point(j) = at(j) - step;
      const model::TorqueLaw::Affine minus = law_.affine(input_, qp, qdp);
      jacobian.col(j) = ((plus.gain * u + plus.offset) - (minus.gain * u + minus.offset)) / (2.0 * step);
      point(j) = at(j);
    }
  };
  differentiate(qp, q, d_q);
  differentiate(qdp, qd, d_qd);
}

}  // namespace coop::control
