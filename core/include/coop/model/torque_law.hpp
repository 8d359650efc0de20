#pragma once
// One agent's inner loop: the torques that make the closed chain follow the NMPC's input (the feedback
// linearizations of docs/dynamics.md, as corrected there), from local data only: the agent's own
// q and q', its load share c, the object's parameters, and the input. Run continuously (inside the plant's
// right-hand side in simulation, the actuator's loop on hardware) with the controller's parameter set.
//
//   object acceleration u (CNMPC, 5):   v = J q',  q'' = J^+ (u - J' q') + Pi J'^T (J J^T)^-1 v - k_N Pi q'
//   joint accelerations u (DNMPC, n):   q'' = u,   the object's acceleration a = J u + J' q'
//   both:  tau = B q'' + h + c J^T (M_o a + h_o(k(q), v))        (a = u for CNMPC)
//
// With exact parameters and consistent inputs the plant follows the prediction exactly (x_o'' = u, or
// q'' = u for every agent), with zero internal wrench. tau is affine in u for a given state, which is what
// the OCP's torque rows use: tau = gain(q, q') u + offset(q, q').
#include <Eigen/Core>

#include "coop/model/dynamics.hpp"

namespace coop::model {

enum class TorqueInput {
  object_acceleration,  ///< CNMPC: u in R^5, m/s^2 and rad/s^2
  joint_acceleration,   ///< DNMPC: u in R^n, the agent's q''
};

class TorqueLaw {
 public:
  /// `share` in [0, 1] (c_i), `null_space_gain` >= 0 (k_N, 1/s: damps the self-motion the CNMPC's
  /// prediction does not contain). Throws coop::Error otherwise.
  TorqueLaw(AgentDynamics agent, ObjectDynamics object, double share, double null_space_gain);

  const AgentDynamics& agent() const { return agent_; }
  double share() const { return share_; }

  struct Affine {
    Eigen::MatrixXd gain;    ///< n x dim(u)
    Eigen::VectorXd offset;  ///< n
  };
  Affine affine(TorqueInput input, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const;
  /// gain u + offset. Throws coop::Error for an input of the wrong size.
  Eigen::VectorXd torque(TorqueInput input, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                         const Eigen::Ref<const Eigen::VectorXd>& u) const;
  /// CNMPC: the same with a self-motion acceleration Pi z added to q'' (n; it does not move the object):
  /// tau + B Pi z.
  Eigen::VectorXd torque(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                         const Eigen::Ref<const Eigen::VectorXd>& object_acceleration, const Eigen::Ref<const Eigen::VectorXd>& self_motion) const;

 private:
  AgentDynamics agent_;
  ObjectDynamics object_;
  double share_, null_space_gain_;
};

}  // namespace coop::model
