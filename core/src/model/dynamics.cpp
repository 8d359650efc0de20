#include "coop/model/dynamics.hpp"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "coop/core/error.hpp"

namespace coop::model {
namespace {

bool non_negative(double x) { return std::isfinite(x) && x >= 0.0; }

// R_nu(psi): q' -> base-frame quasi-velocities [u, v, r, a'] (orthogonal), and its derivative in psi
Eigen::MatrixXd quasi_velocity_map(double psi, int n, bool derivative) {
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(n, n);
  const double c = std::cos(psi), s = std::sin(psi);
  if (derivative) {
    r(0, 0) = -s, r(0, 1) = c, r(1, 0) = -c, r(1, 1) = -s;
    return r;
  }
  r(0, 0) = c, r(0, 1) = s, r(1, 0) = -s, r(1, 1) = c;
  for (int k = 2; k < n; ++k) r(k, k) = 1.0;
  return r;
}

}  // namespace

LinkInertia LinkInertia::uniform(double mass_kg, double length_m) {
  LinkInertia l;
  l.mass_kg = mass_kg;
  l.com_m = 0.5 * length_m;
  l.ixx_kgm2 = l.iyy_kgm2 = mass_kg * length_m * length_m / 12.0;
  return l;
}

AgentInertia AgentInertia::scaled(double f) const {
  AgentInertia a = *this;
  a.base_mass_kg *= f;
  a.base_inertia_kgm2 *= f;
  for (auto& l : a.links) {
    l.mass_kg *= f;
    l.ixx_kgm2 *= f;
    l.iyy_kgm2 *= f;
    l.izz_kgm2 *= f;
  }
  return a;
}

ObjectInertia ObjectInertia::scaled(double f) const { return {mass_kg * f, principal_kgm2 * f}; }

// Per link j: s_j, Y_j, Z_j (its centre of mass in the base's y-z plane) and, for k <= j, dY_j/da_k and
// dZ_j/da_k. Every term is l sin s or l cos s, so d^2Y_j/da_k da_l = -dZ_j/da_max(k,l) and
// d^2Z_j/da_k da_l = dY_j/da_max(k,l).
struct AgentDynamics::LinkSums {
  int m = 0;
  Eigen::VectorXd s, sin_s, cos_s, y, z;
  Eigen::MatrixXd dy, dz;  // (j, k), zero for k > j
};

AgentDynamics::AgentDynamics(AgentModel kinematics, AgentInertia inertia, double gravity_m_s2)
    : kinematics_(std::move(kinematics)), inertia_(std::move(inertia)), gravity_(gravity_m_s2) {
  const int m = kinematics_.links(), n = kinematics_.dof();
  if (static_cast<int>(inertia_.links.size()) != m)
    throw Error("agent dynamics: " + std::to_string(inertia_.links.size()) + " link inertias for " + std::to_string(m) + " links");
  if (!inertia_.damping.empty() && static_cast<int>(inertia_.damping.size()) != n)
    throw Error("agent dynamics: " + std::to_string(inertia_.damping.size()) + " damping coefficients for " + std::to_string(n) +
                " coordinates");
  if (!(std::isfinite(inertia_.base_mass_kg) && inertia_.base_mass_kg > 0.0)) throw Error("agent dynamics: the base mass must be > 0 kg");
  if (!non_negative(inertia_.base_inertia_kgm2)) throw Error("agent dynamics: the base inertia must be >= 0 kg m^2");
  for (int j = 0; j < m; ++j) {
    const auto& l = inertia_.links[j];
    const std::string which = "agent dynamics: link " + std::to_string(j + 1) + ": ";
    if (!non_negative(l.mass_kg)) throw Error(which + "the mass must be >= 0 kg");
    if (!std::isfinite(l.com_m)) throw Error(which + "the centre of mass must be finite");
    if (!non_negative(l.ixx_kgm2) || !non_negative(l.iyy_kgm2) || !non_negative(l.izz_kgm2))
      throw Error(which + "the moments of inertia must be >= 0 kg m^2");
  }
  for (double d : inertia_.damping)
    if (!non_negative(d)) throw Error("agent dynamics: damping coefficients must be >= 0");
  if (!std::isfinite(gravity_)) throw Error("agent dynamics: gravity must be finite");
}

AgentDynamics::LinkSums AgentDynamics::link_sums(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  LinkSums s;
  const auto& l = kinematics_.link_lengths_m();
  s.m = kinematics_.links();
  const int m = s.m;
  s.s.resize(m), s.sin_s.resize(m), s.cos_s.resize(m), s.y.resize(m), s.z.resize(m);
  s.dy = Eigen::MatrixXd::Zero(m, m);
  s.dz = Eigen::MatrixXd::Zero(m, m);
  double sum = 0.0;
  for (int j = 0; j < m; ++j) {
    sum += q(kBaseDof + j);
    s.s(j) = sum;
    s.sin_s(j) = std::sin(sum);
    s.cos_s(j) = std::cos(sum);
  }
  for (int j = 0; j < m; ++j) {
    const double r = inertia_.links[j].com_m;
    // suffix sums over i in [k, j): walk k down from j
    double ys = r * s.cos_s(j), zs = r * s.sin_s(j);
    for (int k = j; k >= 0; --k) {
      if (k < j) {
        ys += l[k] * s.cos_s(k);
        zs += l[k] * s.sin_s(k);
      }
      s.dy(j, k) = -ys;
      s.dz(j, k) = -zs;
    }
    // Y_j = -(sum_{i<j} l_i sin s_i + r sin s_j), Z_j = sum_{i<j} l_i cos s_i + r cos s_j
    double y = -r * s.sin_s(j), z = r * s.cos_s(j);
    for (int i = 0; i < j; ++i) {
      y -= l[i] * s.sin_s(i);
      z += l[i] * s.cos_s(i);
    }
    s.y(j) = y;
    s.z(j) = z;
  }
  return s;
}

Eigen::MatrixXd AgentDynamics::body_mass_matrix(const LinkSums& s) const {
  const int m = s.m, n = kBaseDof + m;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, n);
  double total = inertia_.base_mass_kg, first_moment = 0.0, yaw = inertia_.base_inertia_kgm2;
  for (int j = 0; j < m; ++j) {
    const auto& li = inertia_.links[j];
    total += li.mass_kg;
    first_moment += li.mass_kg * s.y(j);
    yaw += li.mass_kg * s.y(j) * s.y(j) + li.iyy_kgm2 * s.sin_s(j) * s.sin_s(j) + li.izz_kgm2 * s.cos_s(j) * s.cos_s(j);
  }
  b(0, 0) = b(1, 1) = total;
  b(0, 2) = b(2, 0) = -first_moment;
  b(2, 2) = yaw;
  for (int k = 0; k < m; ++k) {
    double v = 0.0;
    for (int j = k; j < m; ++j) v += inertia_.links[j].mass_kg * s.dy(j, k);
    b(1, kBaseDof + k) = b(kBaseDof + k, 1) = v;
    for (int l = k; l < m; ++l) {
      double a = 0.0;
      for (int j = l; j < m; ++j) {  // nonzero only for k, l <= j
        const auto& li = inertia_.links[j];
        a += li.mass_kg * (s.dy(j, k) * s.dy(j, l) + s.dz(j, k) * s.dz(j, l)) + li.ixx_kgm2;
      }
      b(kBaseDof + k, kBaseDof + l) = b(kBaseDof + l, kBaseDof + k) = a;
    }
  }
  return b;
}

Eigen::MatrixXd AgentDynamics::mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  kinematics_.check_state(q);
  const Eigen::MatrixXd r = quasi_velocity_map(q(2), dof(), false);
  return r.transpose() * body_mass_matrix(link_sums(q)) * r;
}

std::vector<Eigen::MatrixXd> AgentDynamics::mass_matrix_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  kinematics_.check_state(q);
  const int m = kinematics_.links(), n = dof();
  const LinkSums s = link_sums(q);
  const Eigen::MatrixXd r = quasi_velocity_map(q(2), n, false), dr = quasi_velocity_map(q(2), n, true);
  const Eigen::MatrixXd b_nu = body_mass_matrix(s);
  std::vector<Eigen::MatrixXd> out(n, Eigen::MatrixXd::Zero(n, n));
  out[2] = dr.transpose() * b_nu * r + r.transpose() * b_nu * dr;
  // second derivatives of Y_j, Z_j in a_k, a_l: through max(k, l)
  auto d2y = [&](int j, int k, int l) { const int h = std::max(k, l); return h <= j ? -s.dz(j, h) : 0.0; };
  auto d2z = [&](int j, int k, int l) { const int h = std::max(k, l); return h <= j ? s.dy(j, h) : 0.0; };
  for (int p = 0; p < m; ++p) {  // d/da_p of B_nu
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, n);
    double first = 0.0, yaw = 0.0;
    for (int j = p; j < m; ++j) {
      const auto& li = inertia_.links[j];
      first += li.mass_kg * s.dy(j, p);
      yaw += 2.0 * li.mass_kg * s.y(j) * s.dy(j, p) + 2.0 * (li.iyy_kgm2 - li.izz_kgm2) * s.sin_s(j) * s.cos_s(j);
    }
    d(0, 2) = d(2, 0) = -first;
    d(2, 2) = yaw;
    for (int k = 0; k < m; ++k) {
      double v = 0.0;
      for (int j = std::max(k, p); j < m; ++j) v += inertia_.links[j].mass_kg * d2y(j, k, p);
      d(1, kBaseDof + k) = d(kBaseDof + k, 1) = v;
      for (int l = k; l < m; ++l) {
        double a = 0.0;
        for (int j = std::max(l, p); j < m; ++j) {
          const double mj = inertia_.links[j].mass_kg;
          a += mj * (d2y(j, k, p) * s.dy(j, l) + s.dy(j, k) * d2y(j, l, p) + d2z(j, k, p) * s.dz(j, l) + s.dz(j, k) * d2z(j, l, p));
        }
        d(kBaseDof + k, kBaseDof + l) = d(kBaseDof + l, kBaseDof + k) = a;
      }
    }
    out[kBaseDof + p] = r.transpose() * d * r;
  }
  return out;
}

Eigen::MatrixXd AgentDynamics::coriolis_matrix(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const {
  kinematics_.check_state(qd);
  const int n = dof();
  const auto db = mass_matrix_derivatives(q);
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < n; ++k)
    for (int l = 0; l < n; ++l)
      for (int j = 0; j < n; ++j) c(k, l) += 0.5 * (db[j](k, l) + db[l](k, j) - db[k](l, j)) * qd(j);
  return c;
}

Eigen::VectorXd AgentDynamics::gravity_force(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  kinematics_.check_state(q);
  const int m = kinematics_.links();
  const LinkSums s = link_sums(q);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dof());
  for (int k = 0; k < m; ++k) {
    double v = 0.0;
    for (int j = k; j < m; ++j) v += inertia_.links[j].mass_kg * s.dz(j, k);
    g(kBaseDof + k) = gravity_ * v;
  }
  return g;
}

Eigen::VectorXd AgentDynamics::damping_force(const Eigen::Ref<const Eigen::VectorXd>& qd) const {
  if (inertia_.damping.empty()) return Eigen::VectorXd::Zero(qd.size());
  return Eigen::Map<const Eigen::VectorXd>(inertia_.damping.data(), dof()).cwiseProduct(qd);
}

Eigen::VectorXd AgentDynamics::bias_force(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const {
  kinematics_.check_state(qd);
  const int n = dof();
  // N q' = B' q' - 1/2 [q'^T dB/dq_k q']_k
  const auto db = mass_matrix_derivatives(q);
  Eigen::VectorXd h = gravity_force(q) + damping_force(qd);
  for (int k = 0; k < n; ++k) {
    if (qd(k) != 0.0) h.noalias() += db[k] * qd * qd(k);
    h(k) -= 0.5 * qd.dot(db[k] * qd);
  }
  return h;
}

double AgentDynamics::kinetic_energy(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd) const {
  kinematics_.check_state(qd);
  return 0.5 * qd.dot(mass_matrix(q) * qd);
}

double AgentDynamics::potential_energy(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  kinematics_.check_state(q);
  const LinkSums s = link_sums(q);
  double v = 0.0;
  for (int j = 0; j < s.m; ++j) v += inertia_.links[j].mass_kg * s.z(j);
  return gravity_ * v;
}

void AgentDynamics::terms(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd, AgentTerms& out) const {
  out.mass = mass_matrix(q);
  out.mass_factor.compute(out.mass);
  if (out.mass_factor.info() != Eigen::Success) throw Error("agent dynamics: the mass matrix is not positive definite");
  out.bias = bias_force(q, qd);
  out.jacobian.resize(kPoseDim, dof());
  kinematics_.object_pose_jacobian(q, out.jacobian);
  out.jacobian_rate_velocity = kinematics_.object_pose_acceleration_bias(q, qd);
}

// ------------------------------------------------------------------------------------------------ object

ObjectDynamics::ObjectDynamics(ObjectInertia inertia, double gravity_m_s2) : inertia_(std::move(inertia)), gravity_(gravity_m_s2) {
  if (!(std::isfinite(inertia_.mass_kg) && inertia_.mass_kg > 0.0)) throw Error("object dynamics: the mass must be > 0 kg");
  for (int k = 0; k < 3; ++k)
    if (!non_negative(inertia_.principal_kgm2(k))) throw Error("object dynamics: the principal moments must be >= 0 kg m^2");
  if (!std::isfinite(gravity_)) throw Error("object dynamics: gravity must be finite");
}

Eigen::Matrix<double, kPoseDim, kPoseDim> ObjectDynamics::mass_matrix(const Pose5& pose) const {
  const double s = std::sin(pose(3)), c = std::cos(pose(3));
  const Eigen::Vector3d& i = inertia_.principal_kgm2;
  Eigen::Matrix<double, kPoseDim, kPoseDim> m = Eigen::Matrix<double, kPoseDim, kPoseDim>::Zero();
  m(0, 0) = m(1, 1) = m(2, 2) = inertia_.mass_kg;
  m(3, 3) = i(0);
  m(4, 4) = i(1) * s * s + i(2) * c * c;
  return m;
}

Pose5 ObjectDynamics::bias_force(const Pose5& pose, const Pose5& v) const {
  const double s = std::sin(pose(3)), c = std::cos(pose(3));
  const double d = inertia_.principal_kgm2(1) - inertia_.principal_kgm2(2);
  Pose5 h = Pose5::Zero();
  h(2) = inertia_.mass_kg * gravity_;
  h(3) = -d * s * c * v(4) * v(4);
  h(4) = 2.0 * d * s * c * v(3) * v(4);
  return h;
}

double ObjectDynamics::kinetic_energy(const Pose5& pose, const Pose5& v) const { return 0.5 * v.dot(mass_matrix(pose) * v); }

double ObjectDynamics::potential_energy(const Pose5& pose) const { return inertia_.mass_kg * gravity_ * pose(2); }

// -------------------------------------------------------------------------------------------------- team

TeamDynamics::TeamDynamics(std::vector<AgentDynamics> agents, ObjectDynamics object) : agents_(std::move(agents)), object_(std::move(object)) {
  if (agents_.empty()) throw Error("team dynamics: no agents");
  for (const auto& a : agents_)
    if (a.gravity_m_s2() != object_.gravity_m_s2()) throw Error("team dynamics: the agents and the object have different gravity");
}

void TeamDynamics::accelerations(const TeamState& state, const std::vector<AgentTerms>& terms, const std::vector<Eigen::VectorXd>& torque,
                                 TeamAccelerations& out) const {
  const std::size_t n_agents = agents_.size();
  if (terms.size() != n_agents || torque.size() != n_agents || state.q.size() != n_agents)
    throw Error("team dynamics: " + std::to_string(n_agents) + " agents, but " + std::to_string(terms.size()) + " terms and " +
                std::to_string(torque.size()) + " torques");
  using Mat5 = Eigen::Matrix<double, kPoseDim, kPoseDim>;
  Mat5 total = object_.mass_matrix(state.object_pose);
  Pose5 rhs = -object_.bias_force(state.object_pose, state.object_velocity);
  std::vector<Mat5> lambda(n_agents);
  std::vector<Pose5> alone(n_agents);
  out.qdd.resize(n_agents);
  out.grasp_force.resize(n_agents);
  for (std::size_t i = 0; i < n_agents; ++i) {
    const auto& t = terms[i];
    if (torque[i].size() != agents_[i].dof()) throw Error("team dynamics: agent " + std::to_string(i + 1) + ": torque of the wrong size");
    const Eigen::MatrixXd binv_jt = t.mass_factor.solve(t.jacobian.transpose());  // B^-1 J^T (n x 5)
    const Mat5 inv_lambda = t.jacobian * binv_jt;
    Eigen::LLT<Mat5> f(inv_lambda);
    if (f.info() != Eigen::Success) throw Error("team dynamics: agent " + std::to_string(i + 1) + ": J B^-1 J^T is singular (J lost rank)");
    lambda[i] = f.solve(Mat5::Identity());
    out.qdd[i] = t.mass_factor.solve(torque[i] - t.bias);  // B^-1 (tau - h), finished below
    alone[i] = t.jacobian * out.qdd[i] + t.jacobian_rate_velocity;
    total += lambda[i];
    rhs.noalias() += lambda[i] * alone[i];
  }
  out.object_acceleration = total.llt().solve(rhs);
  for (std::size_t i = 0; i < n_agents; ++i) {
    const auto& t = terms[i];
    out.grasp_force[i] = lambda[i] * (alone[i] - out.object_acceleration);
    out.qdd[i] -= t.mass_factor.solve(t.jacobian.transpose() * out.grasp_force[i]);
  }
}

std::vector<Pose5> TeamDynamics::internal_force(const TeamState& state, const TeamAccelerations& acc, const std::vector<double>& shares) const {
  if (shares.size() != agents_.size()) throw Error("team dynamics: one load share per agent");
  const Pose5 needed = object_.mass_matrix(state.object_pose) * acc.object_acceleration + object_.bias_force(state.object_pose, state.object_velocity);
  std::vector<Pose5> out(agents_.size());
  for (std::size_t i = 0; i < agents_.size(); ++i) out[i] = acc.grasp_force[i] - shares[i] * needed;
  return out;
}

double TeamDynamics::energy(const TeamState& state) const {
  double e = object_.kinetic_energy(state.object_pose, state.object_velocity) + object_.potential_energy(state.object_pose);
  for (std::size_t i = 0; i < agents_.size(); ++i)
    e += agents_[i].kinetic_energy(state.q[i], state.qd[i]) + agents_[i].potential_energy(state.q[i]);
  return e;
}

}  // namespace coop::model
