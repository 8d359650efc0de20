#pragma once
// The dynamic model (docs/dynamics.md): one agent's joint-space dynamics (a planar rigid base driven by its
// planar wrench, an m-link arm in the base's y-z plane), the object's in its 5-D pose, and the team's
// closed chain (every agent rigidly holds the object) solved in closed form.
//
//   agent i:  B_i(q_i) q_i'' + h_i(q_i, q_i') = tau_i - J_i^T F_i,   h_i = N_i q_i' + g_i(q_i) + D_i q_i'
//   object:   M_o(x_o) x_o'' + h_o(x_o, x_o') = sum_i F_i
//   grasp:    J_i q_i'' + J_i' q_i' = x_o''                           (J_i = dk_i/dq_i, 5 x n_i)
//
// tau_i = [f_x, f_y, mu_z, tau_1 .. tau_m] (N, N, N m, N m...) is conjugate to q_i: the base's force in the
// world frame, its yaw torque, the joint torques. F_i in R^5 is the generalized force agent i applies to
// the object (N, N, N, N m about the roll axis a(psi), N m about z). B_i, N_i, g_i are derived in
// docs/dynamics.md (the thesis names them and gives no formula); N_i is the Christoffel form, so that
// B_i' - 2 N_i is skew. No friction, no wheel dynamics (the thesis has none); optional viscous damping D_i.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "coop/model/agent.hpp"

namespace coop::model {

constexpr double kStandardGravity = 9.8;  ///< m/s^2, the thesis' Table 1.2

/// One arm link: mass, centre of mass at `com_m` from its joint along the link, principal moments about its
/// centre of mass in the link frame Rz(psiB) Rx(s_j): x the joint axis, z along the link.
struct LinkInertia {
  double mass_kg = 0.0;
  double com_m = 0.0;
  double ixx_kgm2 = 0.0, iyy_kgm2 = 0.0, izz_kgm2 = 0.0;
  /// A uniform slender link of length l: com l/2, Ixx = Iyy = m l^2 / 12, Izz = 0 (docs/dynamics.md).
  static LinkInertia uniform(double mass_kg, double length_m);
};

struct AgentInertia {
  double base_mass_kg = 0.0;
  double base_inertia_kgm2 = 0.0;  ///< about the base's z axis, at the base origin
  std::vector<LinkInertia> links;
  /// Viscous damping per coordinate (n entries, N s/m and N m s/rad), empty: none.
  std::vector<double> damping;
  /// Every mass and moment times `factor` (a controller's model off by a factor: mismatch studies).
  AgentInertia scaled(double factor) const;
};

/// One agent's dynamic terms at (q, q'), what every use needs once per evaluation.
struct AgentTerms {
  Eigen::MatrixXd mass;          ///< B (n x n)
  Eigen::LLT<Eigen::MatrixXd> mass_factor;
  Eigen::VectorXd bias;          ///< h = N q' + g + D q' (n)
  Eigen::MatrixXd jacobian;      ///< J = dk/dq (5 x n)
  Pose5 jacobian_rate_velocity;  ///< J' q'
};

class AgentDynamics {
 public:
  /// Throws coop::Error when the inertia does not fit the kinematics (one LinkInertia per link, damping
  /// empty or n entries) or a mass or moment is negative or non-finite, or the base mass is not positive.
  AgentDynamics(AgentModel kinematics, AgentInertia inertia, double gravity_m_s2 = kStandardGravity);

  const AgentModel& kinematics() const { return kinematics_; }
  const AgentInertia& inertia() const { return inertia_; }
  double gravity_m_s2() const { return gravity_; }
  int dof() const { return kinematics_.dof(); }

  /// B(q), n x n, symmetric positive definite.
  Eigen::MatrixXd mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// dB/dq_k for k = 0..n-1 (zero for xB, yB: they are cyclic).
  std::vector<Eigen::MatrixXd> mass_matrix_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The Christoffel matrix N(q, q'): N q' is the Coriolis and centrifugal force, B' - 2N is skew.
  Eigen::MatrixXd coriolis_matrix(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const;
  /// g(q) = dV/dq.
  Eigen::VectorXd gravity_force(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// h(q, q') = N q' + g + D q'.
  Eigen::VectorXd bias_force(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const;
  double kinetic_energy(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const;
  /// V = g sum_j m_j Z_j (the base's centre of mass is at height 0).
  double potential_energy(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The damping's force D q' (zero without damping).
  Eigen::VectorXd damping_force(const Eigen::Ref<const Eigen::VectorXd>& qd) const;

  /// Everything at (q, q') in one pass: B and its Cholesky factor, h, J, J' q'. Throws coop::Error when
  /// B is not positive definite (a non-physical inertia).
  void terms(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd, AgentTerms& out) const;

 private:
  struct LinkSums;
  LinkSums link_sums(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  Eigen::MatrixXd body_mass_matrix(const LinkSums& s) const;  // B_nu(a), base-frame quasi-velocities

  AgentModel kinematics_;
  AgentInertia inertia_;
  double gravity_;
};

/// The object: a rigid body with its centre of mass at O, principal moments in O's frame.
struct ObjectInertia {
  double mass_kg = 0.0;
  Eigen::Vector3d principal_kgm2 = Eigen::Vector3d::Zero();
  ObjectInertia scaled(double factor) const;
};

class ObjectDynamics {
 public:
  /// Throws coop::Error for a non-positive mass or a negative or non-finite moment.
  explicit ObjectDynamics(ObjectInertia inertia, double gravity_m_s2 = kStandardGravity);
  const ObjectInertia& inertia() const { return inertia_; }
  double gravity_m_s2() const { return gravity_; }
  /// M_o(x_o) = diag(m, m, m, I1, I2 sin^2 roll + I3 cos^2 roll): E^T blkdiag(m I, R I_o R^T) E.
  Eigen::Matrix<double, kPoseDim, kPoseDim> mass_matrix(const Pose5& pose) const;
  /// h_o(x_o, x_o'): gravity (the force that holds it: + m g on z) and the gyroscopic terms.
  Pose5 bias_force(const Pose5& pose, const Pose5& velocity) const;
  double kinetic_energy(const Pose5& pose, const Pose5& velocity) const;
  double potential_energy(const Pose5& pose) const;

 private:
  ObjectInertia inertia_;
  double gravity_;
};

/// The team's state: every agent's q and q', the object's pose and pose rate.
struct TeamState {
  std::vector<Eigen::VectorXd> q, qd;
  Pose5 object_pose = Pose5::Zero(), object_velocity = Pose5::Zero();
};

/// What the closed chain does under given torques.
struct TeamAccelerations {
  std::vector<Eigen::VectorXd> qdd;
  Pose5 object_acceleration = Pose5::Zero();
  std::vector<Pose5> grasp_force;  ///< F_i, on the object
};

class TeamDynamics {
 public:
  /// Throws coop::Error for no agents or agents and object with different gravity.
  TeamDynamics(std::vector<AgentDynamics> agents, ObjectDynamics object);
  const std::vector<AgentDynamics>& agents() const { return agents_; }
  const ObjectDynamics& object() const { return object_; }

  /// The closed form of docs/dynamics.md (O(N)): Lambda_i = (J_i B_i^-1 J_i^T)^-1,
  /// a_i = J_i B_i^-1 (tau_i - h_i) + J_i' q_i', (M_o + sum Lambda_i) x_o'' = sum Lambda_i a_i - h_o,
  /// F_i = Lambda_i (a_i - x_o''), q_i'' = B_i^-1 (tau_i - h_i - J_i^T F_i). `terms` are each agent's
  /// AgentTerms at the state (computed by the caller, who usually needs them for the torques too).
  void accelerations(const TeamState& state, const std::vector<AgentTerms>& terms, const std::vector<Eigen::VectorXd>& torque,
                     TeamAccelerations& out) const;

  /// The internal wrench: F_i - c_i (M_o x_o'' + h_o), zero-sum over the agents (docs/dynamics.md).
  std::vector<Pose5> internal_force(const TeamState& state, const TeamAccelerations& acc, const std::vector<double>& shares) const;

  /// Kinetic + potential energy of the agents and the object.
  double energy(const TeamState& state) const;

 private:
  std::vector<AgentDynamics> agents_;
  ObjectDynamics object_;
};

}  // namespace coop::model
