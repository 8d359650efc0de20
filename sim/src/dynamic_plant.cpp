#include "coop/sim/dynamic_plant.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>

#include "coop/core/error.hpp"
#include "coop/model/rotation.hpp"

namespace coop::sim {
namespace {

constexpr int kPose = model::kPoseDim;
constexpr int kMaxPositionIterations = 3;
constexpr double kPositionTolerance = 1e-12;

// k_i(q_i) - x_o, roll and yaw wrapped to (-pi, pi]
model::Pose5 pose_residual(const model::AgentModel& a, const Eigen::VectorXd& q, const model::Pose5& x_o) {
  model::Pose5 c = a.object_pose(q) - x_o;
  c(3) = model::wrap_angle(c(3));
  c(4) = model::wrap_angle(c(4));
  return c;
}

}  // namespace

DynamicPlant::DynamicPlant(model::TeamDynamics truth, const model::TeamState& initial, DynamicPlantOptions options)
    : truth_(std::move(truth)), options_(std::move(options)) {
  const auto& agents = truth_.agents();
  const std::size_t n = agents.size();
  if (initial.q.size() != n || initial.qd.size() != n)
    throw Error("dynamic plant: " + std::to_string(n) + " agents, the initial state has " + std::to_string(initial.q.size()));
  for (std::size_t i = 0; i < n; ++i) {
    const int dof = agents[i].dof();
    if (initial.q[i].size() != dof || initial.qd[i].size() != dof || !initial.q[i].allFinite() || !initial.qd[i].allFinite())
      throw Error("dynamic plant: agent " + std::to_string(i + 1) + ": the initial q and q' need " + std::to_string(dof) + " finite entries");
    offset_.push_back(n_total_);
    n_total_ += dof;
  }
  for (const auto* limits : {&options_.torque_min, &options_.torque_max}) {
    if (limits->empty()) continue;
    if (limits->size() != n) throw Error("dynamic plant: torque limits for " + std::to_string(limits->size()) + " of " + std::to_string(n) + " agents");
    for (std::size_t i = 0; i < n; ++i)
      if ((*limits)[i].size() != agents[i].dof())
        throw Error("dynamic plant: agent " + std::to_string(i + 1) + ": torque limits need " + std::to_string(agents[i].dof()) + " entries");
  }
  if (options_.load_shares.empty()) options_.load_shares.assign(n, 1.0 / static_cast<double>(n));
  if (options_.load_shares.size() != n) throw Error("dynamic plant: one load share per agent");
  state_ = initial;
  project(state_);
  terms_.resize(n);
  torque_.resize(n);
  CvodeIntegrator::Options o;
  o.method = CvodeIntegrator::Method::bdf;
  o.relative_tolerance = options_.relative_tolerance;
  o.absolute_tolerance = options_.absolute_tolerance;
  if (options_.projection)
    o.projection = [this](double, const Eigen::VectorXd& y, Eigen::VectorXd& c, Eigen::Ref<Eigen::VectorXd> e) { projection(y, c, e); };
  integrator_ = std::make_unique<CvodeIntegrator>(
      2 * (n_total_ + kPose) + 1, [this](double t, const Eigen::VectorXd& y, Eigen::VectorXd& ydot) { rhs(t, y, ydot); }, std::move(o));
  sample_.torque.assign(n, Eigen::VectorXd());
  for (std::size_t i = 0; i < n; ++i) sample_.torque[i] = Eigen::VectorXd::Zero(agents[i].dof());
  const auto r = residuals(state_);
  sample_.energy_j = truth_.energy(state_);
  sample_.position_residual = r.first;
  sample_.velocity_residual = r.second;
}

DynamicPlant::~DynamicPlant() = default;

void DynamicPlant::unpack(const Eigen::VectorXd& y, model::TeamState& s) const {
  const std::size_t n = truth_.agents().size();
  s.q.resize(n);
  s.qd.resize(n);
  const int vel = n_total_ + kPose;
  for (std::size_t i = 0; i < n; ++i) {
    const int dof = truth_.agents()[i].dof();
    s.q[i] = y.segment(offset_[i], dof);
    s.qd[i] = y.segment(vel + offset_[i], dof);
  }
  s.object_pose = y.segment<kPose>(n_total_);
  s.object_velocity = y.segment<kPose>(vel + n_total_);
}

void DynamicPlant::pack(const model::TeamState& s, double work, Eigen::VectorXd& y) const {
  y.resize(2 * (n_total_ + kPose) + 1);
  const int vel = n_total_ + kPose;
  for (std::size_t i = 0; i < s.q.size(); ++i) {
    y.segment(offset_[i], s.q[i].size()) = s.q[i];
    y.segment(vel + offset_[i], s.qd[i].size()) = s.qd[i];
  }
  y.segment<kPose>(n_total_) = s.object_pose;
  y.segment<kPose>(vel + n_total_) = s.object_velocity;
  y(y.size() - 1) = work;
}

Eigen::VectorXd DynamicPlant::saturate(std::size_t i, const Eigen::VectorXd& tau, bool* hit) const {
  if (tau.size() != truth_.agents()[i].dof() || !tau.allFinite())
    throw Error("dynamic plant: agent " + std::to_string(i + 1) + ": the inner loop's torque is not " + std::to_string(truth_.agents()[i].dof()) +
                " finite numbers");
  Eigen::VectorXd out = tau;
  if (!options_.torque_min.empty()) out = out.cwiseMax(options_.torque_min[i]);
  if (!options_.torque_max.empty()) out = out.cwiseMin(options_.torque_max[i]);
  if (hit) *hit = (out - tau).cwiseAbs().maxCoeff() > 0.0;
  return out;
}

void DynamicPlant::rhs(double t, const Eigen::VectorXd& y, Eigen::VectorXd& ydot) {
  unpack(y, scratch_);
  const auto& agents = truth_.agents();
  double power = 0.0;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    agents[i].terms(scratch_.q[i], scratch_.qd[i], terms_[i]);
    torque_[i] = saturate(i, (*source_)(i, t, scratch_.q[i], scratch_.qd[i]), nullptr);
    power += torque_[i].dot(scratch_.qd[i]) - scratch_.qd[i].dot(agents[i].damping_force(scratch_.qd[i]));
  }
  truth_.accelerations(scratch_, terms_, torque_, acc_);
  ydot.resize(y.size());
  const int vel = n_total_ + kPose;
  ydot.head(vel) = y.segment(vel, vel);  // q' and x_o'
  for (std::size_t i = 0; i < agents.size(); ++i) ydot.segment(vel + offset_[i], agents[i].dof()) = acc_.qdd[i];
  ydot.segment<kPose>(vel + n_total_) = acc_.object_acceleration;
  ydot(ydot.size() - 1) = power;
}

// The grasp constraints' metric at a state: A = [blkdiag(J_i), -I~], W = blkdiag(B_i, M_o), and the factor of
// S = A W^-1 A^T (S_ii = J_i B_i^-1 J_i^T + M_o^-1, S_ij = M_o^-1). remove() takes out of (x_i, x_o) the
// W-orthogonal part that violates J_i x_i - x_o = c: x -= W^-1 A^T S^-1 c, i.e. x_i -= B_i^-1 J_i^T l_i,
// x_o += M_o^-1 sum l_i.
struct DynamicPlant::GraspMetric {
  std::vector<Eigen::MatrixXd> jacobian, binv_jt;  // J_i, B_i^-1 J_i^T
  Eigen::Matrix<double, kPose, kPose> m_inv;
  Eigen::LDLT<Eigen::MatrixXd> schur;

  GraspMetric(const model::TeamDynamics& truth, const model::TeamState& s) {
    const auto& agents = truth.agents();
    const std::size_t n = agents.size();
    Eigen::MatrixXd m(kPose * n, kPose * n);
    m_inv = truth.object().mass_matrix(s.object_pose).inverse();
    jacobian.resize(n);
    binv_jt.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      jacobian[i].resize(kPose, agents[i].dof());
      agents[i].kinematics().object_pose_jacobian(s.q[i], jacobian[i]);
      binv_jt[i] = agents[i].mass_matrix(s.q[i]).llt().solve(jacobian[i].transpose());
      for (std::size_t k = 0; k < n; ++k) m.block<kPose, kPose>(kPose * i, kPose * k) = m_inv;
      m.block<kPose, kPose>(kPose * i, kPose * i) += jacobian[i] * binv_jt[i];
    }
    schur.compute(m);
  }
  /// J_i x_i - x_o, stacked (the linearized constraint of a velocity or an error)
  Eigen::VectorXd linear_residual(const std::vector<Eigen::VectorXd>& x, const model::Pose5& x_o) const {
    Eigen::VectorXd c(kPose * jacobian.size());
    for (std::size_t i = 0; i < jacobian.size(); ++i) c.segment<kPose>(kPose * i) = jacobian[i] * x[i] - x_o;
    return c;
  }
  void remove(const Eigen::VectorXd& c, std::vector<Eigen::VectorXd>& x, model::Pose5& x_o) const {
    const Eigen::VectorXd l = schur.solve(c);
    model::Pose5 sum = model::Pose5::Zero();
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] -= binv_jt[i] * l.segment<kPose>(kPose * i);
      sum += l.segment<kPose>(kPose * i);
    }
    x_o += m_inv * sum;
  }
};

void DynamicPlant::project(model::TeamState& s) const { project_state(s); }

DynamicPlant::GraspMetric DynamicPlant::project_state(model::TeamState& s) const {
  const auto& agents = truth_.agents();
  const std::size_t n = agents.size();
  Eigen::VectorXd c(kPose * n);
  for (int it = 0; it < kMaxPositionIterations; ++it) {  // positions by Gauss-Newton
    for (std::size_t i = 0; i < n; ++i) c.segment<kPose>(kPose * i) = pose_residual(agents[i].kinematics(), s.q[i], s.object_pose);
    if (c.cwiseAbs().maxCoeff() < kPositionTolerance) break;
    GraspMetric(truth_, s).remove(c, s.q, s.object_pose);
  }
  GraspMetric metric(truth_, s);  // at the projected positions: the velocities, once
  metric.remove(metric.linear_residual(s.qd, s.object_velocity), s.qd, s.object_velocity);
  return metric;
}

std::pair<double, double> DynamicPlant::residuals(const model::TeamState& s) const {
  double p = 0.0, v = 0.0;
  for (std::size_t i = 0; i < truth_.agents().size(); ++i) {
    const auto& a = truth_.agents()[i].kinematics();
    p = std::max(p, pose_residual(a, s.q[i], s.object_pose).cwiseAbs().maxCoeff());
    Eigen::MatrixXd j(kPose, a.dof());
    a.object_pose_jacobian(s.q[i], j);
    v = std::max(v, (j * s.qd[i] - s.object_velocity).cwiseAbs().maxCoeff());
  }
  return {p, v};
}

void DynamicPlant::projection(const Eigen::VectorXd& y, Eigen::VectorXd& correction, Eigen::Ref<Eigen::VectorXd> error) {
  model::TeamState s;
  unpack(y, s);
  const GraspMetric metric = project_state(s);
  Eigen::VectorXd projected;
  pack(s, y(y.size() - 1), projected);
  correction = projected - y;
  if (error.size() == 0) return;
  // the error's position and velocity parts onto the constraints' tangent space at the projected state (the
  // linearized projection, the same map for both parts)
  model::TeamState e;
  unpack(error, e);
  metric.remove(metric.linear_residual(e.q, e.object_pose), e.q, e.object_pose);
  metric.remove(metric.linear_residual(e.qd, e.object_velocity), e.qd, e.object_velocity);
  Eigen::VectorXd projected_error;
  pack(e, error(error.size() - 1), projected_error);
  error = projected_error;
}

const PlantSample& DynamicPlant::advance(double duration_s, const TorqueSource& source) {
  if (!(std::isfinite(duration_s) && duration_s >= 0.0)) throw Error("dynamic plant: the duration must be >= 0 s");
  source_ = &source;
  Eigen::VectorXd y;
  pack(state_, work_j_, y);
  integrator_->integrate(y, t_s_, t_s_ + duration_s);
  unpack(y, state_);
  work_j_ = y(y.size() - 1);
  t_s_ += duration_s;
  log_sample();
  source_ = nullptr;
  return sample_;
}

void DynamicPlant::log_sample() {
  const auto& agents = truth_.agents();
  sample_.time_s = t_s_;
  sample_.energy_j = truth_.energy(state_);
  sample_.work_j = work_j_;
  const auto r = residuals(state_);
  sample_.position_residual = r.first;
  sample_.velocity_residual = r.second;
  sample_.saturated_agents = 0;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    agents[i].terms(state_.q[i], state_.qd[i], terms_[i]);
    bool hit = false;
    torque_[i] = saturate(i, (*source_)(i, t_s_, state_.q[i], state_.qd[i]), &hit);
    sample_.torque[i] = torque_[i];
    if (hit) ++sample_.saturated_agents;
  }
  truth_.accelerations(state_, terms_, torque_, acc_);
  sample_.max_internal_force = 0.0;
  for (const auto& f : truth_.internal_force(state_, acc_, options_.load_shares))
    sample_.max_internal_force = std::max(sample_.max_internal_force, f.norm());
}

long DynamicPlant::integrator_steps() const { return integrator_->steps(); }

}  // namespace coop::sim
