// The dynamic model against what does not depend on it (docs/dynamics.md, "Physics tests"): the 3-D rigid
// bodies' kinetic energy, finite differences of the Lagrangian, the 6-D object, the full KKT system of the
// closed chain.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "coop/core/error.hpp"
#include "coop/model/dynamics.hpp"
#include "coop/model/rotation.hpp"

namespace {

using coop::model::AgentDynamics;
using coop::model::AgentInertia;
using coop::model::AgentModel;
using coop::model::LinkInertia;
using coop::model::ObjectDynamics;
using coop::model::ObjectInertia;
using coop::model::Pose5;

// the thesis' 5.1 agent (links 0.2, 1, 1 m of 1 kg/m, a 10 kg base), with unequal moments so that no term
// hides behind a symmetry
AgentDynamics thesis_agent(double gravity = coop::model::kStandardGravity, bool flipped = false) {
  coop::model::Grasp grasp;
  grasp.translation_m = Eigen::Vector3d(0.03, 0.0, 0.5);
  if (flipped) grasp.rotation = coop::model::rot_x(M_PI);
  AgentModel kin({0.2, 1.0, 1.0}, grasp);
  AgentInertia in;
  in.base_mass_kg = 10.0;
  in.base_inertia_kgm2 = 0.5;
  in.links = {LinkInertia::uniform(0.2, 0.2), LinkInertia::uniform(1.0, 1.0), LinkInertia::uniform(1.0, 1.0)};
  in.links[1].izz_kgm2 = 0.004;
  in.links[2].com_m = 0.4;
  in.links[2].iyy_kgm2 = 0.07;
  return AgentDynamics(kin, in, gravity);
}

Eigen::VectorXd random_vector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(n);
  for (int k = 0; k < n; ++k) v(k) = u(rng);
  return v;
}

// a state inside the 5.1 bounds
Eigen::VectorXd random_state(std::mt19937& rng) {
  Eigen::VectorXd q = random_vector(rng, 6, 1.2);
  q(4) = 0.3 + std::abs(q(4));  // a2 away from 0
  return q;
}

// ---------------------------------------------------------------------------------------- one agent

// T from the 3-D bodies: each link's centre-of-mass velocity and angular velocity by central differences
// along q + t q' (the link frames Rz(psiB) Rx(s_j), the centres at [xB, yB, 0] + Rz(psiB) [0, Y_j, Z_j]),
// summed as 1/2 m v^2 + 1/2 w_body^T I w_body; the base as a planar body.
double body_sum_kinetic_energy(const AgentDynamics& a, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  const auto& l = a.kinematics().link_lengths_m();
  const auto& in = a.inertia();
  auto frames = [&](const Eigen::VectorXd& x, std::vector<Eigen::Vector3d>& p, std::vector<Eigen::Matrix3d>& r) {
    p.clear(), r.clear();
    double s = 0.0;
    Eigen::Vector2d joint(0.0, 0.0);  // joint j in the base's y-z plane
    for (std::size_t j = 0; j < l.size(); ++j) {
      s += x(3 + static_cast<int>(j));
      const Eigen::Vector2d dir(-std::sin(s), std::cos(s));
      const Eigen::Vector2d c = joint + in.links[j].com_m * dir;
      p.push_back(Eigen::Vector3d(x(0), x(1), 0.0) + coop::model::rot_z(x(2)) * Eigen::Vector3d(0.0, c.x(), c.y()));
      r.push_back(coop::model::rot_z(x(2)) * coop::model::rot_x(s));
      joint += l[j] * dir;
    }
  };
  const double eps = 1e-6;
  std::vector<Eigen::Vector3d> p_plus, p_minus;
  std::vector<Eigen::Matrix3d> r_plus, r_minus, r0;
  std::vector<Eigen::Vector3d> p0;
  frames(q + eps * qd, p_plus, r_plus);
  frames(q - eps * qd, p_minus, r_minus);
  frames(q, p0, r0);
  double t = 0.5 * in.base_mass_kg * (qd(0) * qd(0) + qd(1) * qd(1)) + 0.5 * in.base_inertia_kgm2 * qd(2) * qd(2);
  for (std::size_t j = 0; j < l.size(); ++j) {
    const Eigen::Vector3d v = (p_plus[j] - p_minus[j]) / (2 * eps);
    const Eigen::Matrix3d w_hat = r0[j].transpose() * (r_plus[j] - r_minus[j]) / (2 * eps);  // body frame
    const Eigen::Vector3d w(w_hat(2, 1), w_hat(0, 2), w_hat(1, 0));
    const auto& li = in.links[j];
    t += 0.5 * li.mass_kg * v.squaredNorm() +
         0.5 * (li.ixx_kgm2 * w.x() * w.x() + li.iyy_kgm2 * w.y() * w.y() + li.izz_kgm2 * w.z() * w.z());
  }
  return t;
}

TEST(AgentDynamics, KineticEnergyIsTheSumOverTheThreeDimensionalBodies) {
  std::mt19937 rng(3);
  const auto a = thesis_agent();
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_state(rng), qd = random_vector(rng, 6, 1.0);
    const double t = a.kinetic_energy(q, qd);
    EXPECT_NEAR(t, body_sum_kinetic_energy(a, q, qd), 1e-7 * std::max(1.0, t)) << "trial " << trial;
  }
}

TEST(AgentDynamics, MassMatrixIsSymmetricPositiveDefiniteAndYawAndJointsDependOnlyOnTheirAngles) {
  std::mt19937 rng(4);
  const auto a = thesis_agent();
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = random_state(rng);
    const Eigen::MatrixXd b = a.mass_matrix(q);
    EXPECT_LT((b - b.transpose()).cwiseAbs().maxCoeff(), 1e-14);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(b);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-4) << "trial " << trial;
    q(0) += 3.0, q(1) -= 2.0;  // x, y cyclic
    EXPECT_LT((a.mass_matrix(q) - b).cwiseAbs().maxCoeff(), 1e-13);
  }
}

TEST(AgentDynamics, MassMatrixDerivativesMatchCentralDifferences) {
  std::mt19937 rng(5);
  const auto a = thesis_agent();
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = random_state(rng);
    const auto db = a.mass_matrix_derivatives(q);
    for (int k = 0; k < 6; ++k) {
      const double eps = 1e-6;
      Eigen::VectorXd qp = q, qm = q;
      qp(k) += eps, qm(k) -= eps;
      const Eigen::MatrixXd fd = (a.mass_matrix(qp) - a.mass_matrix(qm)) / (2 * eps);
      EXPECT_LT((db[k] - fd).cwiseAbs().maxCoeff(), 1e-7) << "dB/dq_" << k << ", trial " << trial;
    }
  }
}

TEST(AgentDynamics, MassRateMinusTwiceTheCoriolisMatrixIsSkew) {
  std::mt19937 rng(6);
  const auto a = thesis_agent();
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_state(rng), qd = random_vector(rng, 6, 2.0), x = random_vector(rng, 6, 1.0);
    const auto db = a.mass_matrix_derivatives(q);
    Eigen::MatrixXd b_rate = Eigen::MatrixXd::Zero(6, 6);
    for (int k = 0; k < 6; ++k) b_rate += db[k] * qd(k);
    const Eigen::MatrixXd n = a.coriolis_matrix(q, qd);
    EXPECT_NEAR(x.dot((b_rate - 2 * n) * x), 0.0, 1e-12);
    // the Christoffel matrix gives the bias' velocity part
    EXPECT_LT((n * qd - (a.bias_force(q, qd) - a.gravity_force(q))).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Lagrange's equation at q'' = 0: h = d/dt(dT/dq') - dT/dq + dV/dq with d/dt(dT/dq') = B' q' (B' along q'),
// each by central differences of T and V.
TEST(AgentDynamics, BiasAndGravityAreLagrangesEquationByFiniteDifferences) {
  std::mt19937 rng(7);
  const auto a = thesis_agent();
  const double eps = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = random_state(rng), qd = random_vector(rng, 6, 1.5);
    const Eigen::VectorXd b_rate_qd = (a.mass_matrix(q + eps * qd) - a.mass_matrix(q - eps * qd)) * qd / (2 * eps);
    Eigen::VectorXd dt_dq(6), dv_dq(6);
    for (int k = 0; k < 6; ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp(k) += eps, qm(k) -= eps;
      dt_dq(k) = (a.kinetic_energy(qp, qd) - a.kinetic_energy(qm, qd)) / (2 * eps);
      dv_dq(k) = (a.potential_energy(qp) - a.potential_energy(qm)) / (2 * eps);
    }
    EXPECT_LT((a.gravity_force(q) - dv_dq).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial;
    EXPECT_LT((a.bias_force(q, qd) - (b_rate_qd - dt_dq + dv_dq)).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial;
  }
}

TEST(AgentDynamics, StaticHoldingTorquesOfTheThesisAgentAtItsStartPose) {
  // docs/dynamics.md: 26.1, 26.1, 12.25 N m at q(0) with the 5.1 parameters and half the 1 kg object; the
  // arm alone (uniform links, no grasp load) needs g (m2 r2 + m3 (l2 + r3)) sin(pi/4) ... computed here from
  // the closed form of V: at a1 = 0, a2 = a3 = pi/4
  coop::model::Grasp grasp;
  grasp.translation_m = Eigen::Vector3d(0.0, 0.0, 0.5);
  AgentInertia in;
  in.base_mass_kg = 10.0, in.base_inertia_kgm2 = 0.5;
  in.links = {LinkInertia::uniform(0.2, 0.2), LinkInertia::uniform(1.0, 1.0), LinkInertia::uniform(1.0, 1.0)};
  AgentDynamics a(AgentModel({0.2, 1.0, 1.0}, grasp), in);
  Eigen::VectorXd q(6);
  q << 0, 0, 0, 0, M_PI / 4, M_PI / 4;
  const Eigen::VectorXd g = a.gravity_force(q);
  // tau = g(q) + J^T F with F = 0.5 [0, 0, m_o g, 0, 0] (half the object's weight)
  Eigen::MatrixXd j(5, 6);
  a.kinematics().object_pose_jacobian(q, j);
  Pose5 f = Pose5::Zero();
  f(2) = 0.5 * 1.0 * 9.8;
  const Eigen::VectorXd tau = g + j.transpose() * f;
  EXPECT_NEAR(std::abs(tau(3)), 26.1, 0.05);
  EXPECT_NEAR(std::abs(tau(4)), 26.1, 0.05);
  EXPECT_NEAR(std::abs(tau(5)), 12.25, 0.01);
  EXPECT_NEAR(tau(0), 0.0, 1e-12);
  EXPECT_NEAR(tau(2), 0.0, 1e-12);
}

TEST(AgentDynamics, PoseAccelerationBiasIsTheJacobiansRateTimesTheVelocity) {
  std::mt19937 rng(8);
  for (bool flipped : {false, true}) {
    const auto a = thesis_agent(9.8, flipped);
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd q = random_state(rng), qd = random_vector(rng, 6, 1.5);
      const double eps = 1e-6;
      Eigen::MatrixXd jp(5, 6), jm(5, 6);
      a.kinematics().object_pose_jacobian(q + eps * qd, jp);
      a.kinematics().object_pose_jacobian(q - eps * qd, jm);
      const Pose5 fd = (jp - jm) * qd / (2 * eps);
      EXPECT_LT((a.kinematics().object_pose_acceleration_bias(q, qd) - fd).cwiseAbs().maxCoeff(), 1e-7);
    }
  }
}

TEST(AgentDynamics, RefusesInertiaThatDoesNotFitOrIsNotPhysical) {
  coop::model::Grasp grasp;
  AgentModel kin({0.2, 1.0, 1.0}, grasp);
  AgentInertia in;
  in.base_mass_kg = 10.0;
  in.links = {LinkInertia::uniform(0.2, 0.2), LinkInertia::uniform(1.0, 1.0)};
  auto message = [&](const AgentInertia& i) {
    try {
      AgentDynamics(kin, i);
    } catch (const coop::Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(in), "agent dynamics: 2 link inertias for 3 links");
  in.links.push_back(LinkInertia::uniform(1.0, 1.0));
  EXPECT_EQ(message(in), "accepted");
  in.links[1].mass_kg = -1.0;
  EXPECT_EQ(message(in), "agent dynamics: link 2: the mass must be >= 0 kg");
  in.links[1].mass_kg = 1.0;
  in.links[2].iyy_kgm2 = std::nan("");
  EXPECT_EQ(message(in), "agent dynamics: link 3: the moments of inertia must be >= 0 kg m^2");
  in.links[2].iyy_kgm2 = 0.0;
  in.damping = {1.0};
  EXPECT_EQ(message(in), "agent dynamics: 1 damping coefficients for 6 coordinates");
  in.damping.clear();
  in.base_mass_kg = 0.0;
  EXPECT_EQ(message(in), "agent dynamics: the base mass must be > 0 kg");
}

// ------------------------------------------------------------------------------------------- object

// The 6-D form (thesis 2.36) through E(psi) = [[I3, 0, 0], [0, a(psi), e_z]], a(psi) = [cos psi, sin psi, 0]:
// M_o5 = E^T M_o E, h_o5 = E^T (M_o E' x_o' + C_o E x_o' + g_o), R_o = Rz(psi) Rx(phi).
TEST(ObjectDynamics, FiveDimensionalTermsAreTheSixDimensionalBodyThroughTheRateMap) {
  std::mt19937 rng(9);
  const ObjectInertia in{1.3, Eigen::Vector3d(0.0842, 0.05, 0.00167)};
  const ObjectDynamics o(in, 9.8);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose5 x = random_vector(rng, 5, 2.0), v = random_vector(rng, 5, 1.5);
    const double phi = x(3), psi = x(4);
    Eigen::Matrix<double, 6, 5> e = Eigen::Matrix<double, 6, 5>::Zero(), e_rate = Eigen::Matrix<double, 6, 5>::Zero();
    e.topLeftCorner<3, 3>().setIdentity();
    e.block<3, 1>(3, 3) << std::cos(psi), std::sin(psi), 0.0;
    e(5, 4) = 1.0;
    e_rate.block<3, 1>(3, 3) << -std::sin(psi) * v(4), std::cos(psi) * v(4), 0.0;
    const Eigen::Matrix3d r = coop::model::rot_z(psi) * coop::model::rot_x(phi);
    const Eigen::Matrix3d i_world = r * in.principal_kgm2.asDiagonal() * r.transpose();
    Eigen::Matrix<double, 6, 6> m6 = Eigen::Matrix<double, 6, 6>::Zero(), c6 = Eigen::Matrix<double, 6, 6>::Zero();
    m6.topLeftCorner<3, 3>() = in.mass_kg * Eigen::Matrix3d::Identity();
    m6.bottomRightCorner<3, 3>() = i_world;
    const Eigen::Vector3d w = (e * v).tail<3>();
    Eigen::Matrix3d s;
    s << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
    c6.bottomRightCorner<3, 3>() = s * i_world;
    Eigen::Matrix<double, 6, 1> g6 = Eigen::Matrix<double, 6, 1>::Zero();
    g6(2) = in.mass_kg * 9.8;
    EXPECT_LT((o.mass_matrix(x) - e.transpose() * m6 * e).cwiseAbs().maxCoeff(), 1e-13);
    const Pose5 h = e.transpose() * (m6 * e_rate * v + c6 * e * v + g6);
    EXPECT_LT((o.bias_force(x, v) - h).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
  }
}

// ---------------------------------------------------------------------------------------------- team

// The closed form against the full KKT system of the closed chain, at arbitrary (not even consistent)
// states: unknowns [q_1'', .., q_N'', x_o'', F_1, .., F_N],
//   B_i q_i'' + J_i^T F_i = tau_i - h_i,   M_o x_o'' - sum F_i = -h_o,   J_i q_i'' - x_o'' = -J_i' q_i'.
TEST(TeamDynamics, ClosedFormSolvesTheFullKktSystem) {
  std::mt19937 rng(10);
  for (int agents : {1, 2, 3}) {
    std::vector<AgentDynamics> team;
    for (int i = 0; i < agents; ++i) team.push_back(thesis_agent(9.8, i % 2 == 1));
    const coop::model::TeamDynamics dyn(team, ObjectDynamics({1.0, Eigen::Vector3d(0.0842, 0.0842, 0.00167)}, 9.8));
    for (int trial = 0; trial < 5; ++trial) {
      coop::model::TeamState s;
      std::vector<Eigen::VectorXd> tau;
      std::vector<coop::model::AgentTerms> terms(agents);
      for (int i = 0; i < agents; ++i) {
        s.q.push_back(random_state(rng));
        s.qd.push_back(random_vector(rng, 6, 1.0));
        tau.push_back(random_vector(rng, 6, 20.0));
        team[i].terms(s.q[i], s.qd[i], terms[i]);
      }
      s.object_pose = random_vector(rng, 5, 1.0);
      s.object_velocity = random_vector(rng, 5, 1.0);
      coop::model::TeamAccelerations acc;
      dyn.accelerations(s, terms, tau, acc);

      const int n = 6 * agents + 5 + 5 * agents;
      Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
      const int obj = 6 * agents, force = obj + 5;
      for (int i = 0; i < agents; ++i) {
        k.block(6 * i, 6 * i, 6, 6) = terms[i].mass;
        k.block(6 * i, force + 5 * i, 6, 5) = terms[i].jacobian.transpose();
        rhs.segment(6 * i, 6) = tau[i] - terms[i].bias;
        k.block(obj, force + 5 * i, 5, 5) = -Eigen::MatrixXd::Identity(5, 5);
        k.block(force + 5 * i, 6 * i, 5, 6) = terms[i].jacobian;
        k.block(force + 5 * i, obj, 5, 5) = -Eigen::MatrixXd::Identity(5, 5);
        rhs.segment(force + 5 * i, 5) = -terms[i].jacobian_rate_velocity;
      }
      k.block(obj, obj, 5, 5) = dyn.object().mass_matrix(s.object_pose);
      rhs.segment(obj, 5) = -dyn.object().bias_force(s.object_pose, s.object_velocity);
      const Eigen::VectorXd x = k.fullPivLu().solve(rhs);
      const double scale = std::max(1.0, x.cwiseAbs().maxCoeff());
      for (int i = 0; i < agents; ++i) {
        EXPECT_LT((acc.qdd[i] - x.segment(6 * i, 6)).cwiseAbs().maxCoeff(), 1e-11 * scale) << agents << " agents";
        EXPECT_LT((acc.grasp_force[i] - x.segment(force + 5 * i, 5)).cwiseAbs().maxCoeff(), 1e-11 * scale) << agents << " agents";
      }
      EXPECT_LT((acc.object_acceleration - x.segment(obj, 5)).cwiseAbs().maxCoeff(), 1e-11 * scale);
      // the internal wrench sums to zero whatever the shares
      const auto internal = dyn.internal_force(s, acc, std::vector<double>(agents, 1.0 / agents));
      Pose5 sum = Pose5::Zero();
      for (const auto& f : internal) sum += f;
      EXPECT_LT(sum.cwiseAbs().maxCoeff(), 1e-10 * scale);
    }
  }
}

}  // namespace
