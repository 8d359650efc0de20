#include "coop/control/kinematic_problems.hpp"

#include <limits>
#include <type_traits>

#include "coop/core/error.hpp"
#include "coop/core/limits.hpp"
#include "coop/model/dual2.hpp"

namespace coop::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Scratch of one agent's size on the stack (dof <= limits::kMaxJoints): evaluating a stage allocates nothing.
constexpr int kMaxDof = limits::kMaxJoints;
using DofVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using DofMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;
using PoseJacobian = Eigen::Matrix<double, model::kPoseDim, Eigen::Dynamic, 0, model::kPoseDim, kMaxDof>;
using FlowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof + model::kPoseDim,
                                 kMaxDof + model::kPoseDim>;

void check_size(const VectorXd& v, int n, const char* what) {
  if (v.size() != n) throw Error(std::string("kinematic OCP: ") + what + " has " + std::to_string(v.size()) +
                                 " entries, expected " + std::to_string(n));
}

}  // namespace

// ------------------------------------------------------------------------------------------------ agent

AgentProblem::AgentProblem(AgentProblemConfig config) : config_(std::move(config)), n_(config_.model.dof()) {
  for (const auto& [v, name] : {std::pair<const VectorXd&, const char*>{config_.goal, "goal"}, {config_.Q, "Q"},
                                {config_.P, "P"}, {config_.R, "R"}, {config_.state_min, "state_min"},
                                {config_.state_max, "state_max"}, {config_.input_min, "input_min"},
                                {config_.input_max, "input_max"}})
    check_size(v, n_, name);
  if (config_.horizon < 1) throw Error("AgentProblem: horizon must be >= 1");
  if (!(config_.sampling_time_s > 0)) throw Error("AgentProblem: sampling time must be > 0");
  if (!config_.obstacles.empty() && !(config_.object_radius_m > 0.0))
    throw Error("AgentProblem: obstacles need an object radius > 0");
  leader_plan_.assign(config_.horizon + 1, model::Pose5::Zero());
  higher_bases_.assign(config_.higher_ranked_bounds.size(), std::vector<Eigen::Vector3d>(config_.horizon + 1, Eigen::Vector3d::Zero()));
}

void AgentProblem::set_leader_plan(const std::vector<model::Pose5>& poses) {
  if (static_cast<int>(poses.size()) != config_.horizon + 1)
    throw Error("AgentProblem: the leader's plan has " + std::to_string(poses.size()) + " poses, expected " +
                std::to_string(config_.horizon + 1));
  leader_plan_ = poses;
}

void AgentProblem::set_higher_ranked_bases(const std::vector<std::vector<Eigen::Vector3d>>& bases) {
  if (bases.size() != config_.higher_ranked_bounds.size())
    throw Error("AgentProblem: " + std::to_string(bases.size()) + " higher-ranked trajectories, expected " +
                std::to_string(config_.higher_ranked_bounds.size()));
  for (const auto& b : bases)
    if (static_cast<int>(b.size()) != config_.horizon + 1) throw Error("AgentProblem: a higher-ranked trajectory has the wrong length");
  higher_bases_ = bases;
}

int AgentProblem::rows_per_stage() const {
  const int obstacles = static_cast<int>(config_.obstacles.size());
  const bool has_bound = config_.bound.has_value();
  return obstacles + (config_.min_arm_manipulability > 0 ? 1 : 0) + (config_.follower ? model::kPoseDim : 0) +
         (has_bound ? static_cast<int>(config_.higher_ranked_bounds.size()) + obstacles : 0);
}

int AgentProblem::constraint_dim(int stage) const { return stage == 0 ? 0 : rows_per_stage(); }

ocp::ConstraintBounds AgentProblem::constraint_bounds(int stage) const {
  const int rows = constraint_dim(stage);
  ocp::ConstraintBounds b = ocp::ConstraintBounds::nonnegative(rows);
  if (rows == 0) return b;
  int r = 0;
  for (std::size_t o = 0; o < config_.obstacles.size(); ++o, ++r) b.soft[r] = config_.soft.obstacles;
  if (config_.min_arm_manipulability > 0) b.lo(r++) = config_.min_arm_manipulability;
  if (config_.follower) {
    for (int c = 0; c < model::kPoseDim; ++c, ++r) {
      const double eps = c < 3 ? config_.coupling.position_m : config_.coupling.angle_rad;
      b.lo(r) = -eps;
      b.hi(r) = eps;
      b.soft[r] = config_.soft.coupling;
    }
  }
  if (config_.bound) {
    r += static_cast<int>(config_.higher_ranked_bounds.size());
    for (std::size_t o = 0; o < config_.obstacles.size(); ++o, ++r) b.soft[r] = config_.soft.obstacles;
  }
  return b;
}

void AgentProblem::state_bounds(int, VectorXd& lo, VectorXd& hi) const {
  lo = config_.state_min;
  hi = config_.state_max;
}

void AgentProblem::input_bounds(int, VectorXd& lo, VectorXd& hi) const {
  lo = config_.input_min;
  hi = config_.input_max;
}

void AgentProblem::evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageValues& out) const {
  const bool terminal = stage == config_.horizon;
  const double h = config_.sampling_time_s;
  const auto e = x - config_.goal;
  const VectorXd& w = terminal ? config_.P : config_.Q;
  out.cost = e.dot(w.cwiseProduct(e));
  out.cost_grad.head(n_) = 2.0 * w.cwiseProduct(e);
  if (!terminal) {
    out.next = x + h * u;
    out.next_x.setIdentity();
    out.next_u.setIdentity();
    out.next_u *= h;
    out.cost += u.dot(config_.R.cwiseProduct(u));
    out.cost_grad.tail(n_) = 2.0 * config_.R.cwiseProduct(u);
  }
  if (stage == 0) return;
  out.g_jac.setZero();
  const model::Pose5 pose = config_.model.object_pose(x);
  PoseJacobian jac(model::kPoseDim, n_);
  config_.model.object_pose_jacobian(x, jac);
  int r = 0;
  for (const auto& obstacle : config_.obstacles) {
    const auto sv = model::object_obstacle_function(pose.head<3>(), config_.object_radius_m, obstacle);
    out.g(r) = sv.value;
    out.g_jac.row(r).head(n_).noalias() = sv.gradient.transpose() * jac.topRows<3>();
    ++r;
  }
  if (config_.min_arm_manipulability > 0) {
    DofVector grad(n_);
    DofMatrix hess(n_, n_);
    config_.model.arm_manipulability_derivatives(x, grad, hess);
    out.g(r) = config_.model.arm_manipulability(x);
    out.g_jac.row(r).head(n_) = grad.transpose();
    ++r;
  }
  if (config_.follower) {
    for (int c = 0; c < model::kPoseDim; ++c, ++r) {
      out.g(r) = pose(c) - leader_plan_[stage](c);
      out.g_jac.row(r).head(n_) = jac.row(c);
    }
  }
  if (config_.bound) {
    for (std::size_t j = 0; j < config_.higher_ranked_bounds.size(); ++j, ++r) {
      const auto sv = model::agent_agent_separation(x.head<3>(), *config_.bound, higher_bases_[j][stage],
                                                    config_.higher_ranked_bounds[j]);
      out.g(r) = sv.value;
      out.g_jac.row(r).head<3>() = sv.gradient.head<3>().transpose();
    }
    for (const auto& obstacle : config_.obstacles) {
      const auto sv = model::agent_obstacle_separation(x.head<3>(), *config_.bound, obstacle);
      out.g(r) = sv.value;
      out.g_jac.row(r).head<3>() = sv.gradient.transpose();
      ++r;
    }
  }
}

void AgentProblem::lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec&, double sigma,
                                      const ocp::ConstVec&, const ocp::ConstVec& mu, MatrixXd& hess) const {
  const bool terminal = stage == config_.horizon;
  hess.setZero();
  hess.topLeftCorner(n_, n_).diagonal() = 2.0 * sigma * (terminal ? config_.P : config_.Q);
  if (!terminal) hess.bottomRightCorner(n_, n_).diagonal() = 2.0 * sigma * config_.R;
  if (stage == 0) return;
  const model::Pose5 pose = config_.model.object_pose(x);
  PoseJacobian jac(model::kPoseDim, n_);
  config_.model.object_pose_jacobian(x, jac);
  auto hxx = hess.topLeftCorner(n_, n_);
  model::Pose5 pose_weights = model::Pose5::Zero();  // multipliers on k(x)'s components, for one Hessian call
  int r = 0;
  for (const auto& obstacle : config_.obstacles) {
    const auto sv = model::object_obstacle_function(pose.head<3>(), config_.object_radius_m, obstacle);
    const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxDof> hj = sv.hessian * jac.topRows<3>();
    hxx.noalias() += mu(r) * jac.topRows<3>().transpose() * hj;
    pose_weights.head<3>() += mu(r) * sv.gradient;
    ++r;
  }
  if (config_.min_arm_manipulability > 0) {
    DofVector grad(n_);
    DofMatrix h(n_, n_);
    config_.model.arm_manipulability_derivatives(x, grad, h);
    hxx += mu(r) * h;
    ++r;
  }
  if (config_.follower) {
    pose_weights += mu.segment<model::kPoseDim>(r);
    r += model::kPoseDim;
  }
  DofMatrix pose_hess(n_, n_);
  config_.model.object_pose_hessian(x, pose_weights, pose_hess);
  hxx += pose_hess;
  if (config_.bound) {
    for (std::size_t j = 0; j < config_.higher_ranked_bounds.size(); ++j, ++r) {
      const auto sv = model::agent_agent_separation(x.head<3>(), *config_.bound, higher_bases_[j][stage],
                                                    config_.higher_ranked_bounds[j]);
      hxx.topLeftCorner<3, 3>() += mu(r) * sv.hessian.topLeftCorner<3, 3>();
    }
    for (const auto& obstacle : config_.obstacles) {
      const auto sv = model::agent_obstacle_separation(x.head<3>(), *config_.bound, obstacle);
      hxx.topLeftCorner<3, 3>() += mu(r) * sv.hessian;
      ++r;
    }
  }
}

// ------------------------------------------------------------------------------------------------- team

namespace {

using model::reciprocal;
using model::zero_like;

// w = J^+(q) u = J^T (J J^T)^-1 u for any scalar type; q: n entries, u: 5, w: n.
template <class S>
void pseudo_inverse_rate(const model::AgentModel& agent, const S* q, const S* u, S* w) {
  const int n = agent.dof();
  constexpr int m = model::kPoseDim;
  std::array<S, m * model::Dual2::kMaxInputs> jac;
  agent.object_pose_jacobian_generic(q, jac.data());
  auto j = [&](int r, int c) -> const S& { return jac[c * m + r]; };
  const S zero = zero_like(q[0]);
  // G = J J^T (symmetric positive definite away from singularities), solved by LDL^T without pivoting
  S g[m][m];
  for (int r = 0; r < m; ++r)
    for (int c = 0; c <= r; ++c) {
      S acc = zero;
      for (int k = 0; k < n; ++k) acc += j(r, k) * j(c, k);
      g[r][c] = acc;
      g[c][r] = acc;
    }
  S mu[m];
  for (int r = 0; r < m; ++r) mu[r] = u[r];
  for (int p = 0; p < m; ++p) {
    const S inv = reciprocal(g[p][p]);
    for (int r = p + 1; r < m; ++r) {
      const S f = g[r][p] * inv;
      for (int c = p; c < m; ++c) g[r][c] -= f * g[p][c];
      mu[r] -= f * mu[p];
    }
  }
  for (int r = m - 1; r >= 0; --r) {
    S acc = mu[r];
    for (int c = r + 1; c < m; ++c) acc -= g[r][c] * mu[c];
    mu[r] = acc * reciprocal(g[r][r]);
  }
  for (int k = 0; k < n; ++k) {
    S acc = zero;
    for (int r = 0; r < m; ++r) acc += j(r, k) * mu[r];
    w[k] = acc;
  }
}

// Phi(q, u) over one step h (RK4 or Euler of q' = J^+(q) u) and the rate J^+(q) u, with exact first (and,
// kHessian, second) derivatives with respect to [q; u]. J does not depend on the base position (xB, yB), so
// the AD runs over v = [psiB, a_1..a_m, u] only, N = m + 6 inputs, and xB, yB enter as constants with an
// identity derivative of Phi. Without the Hessians (evaluate(), Gauss-Newton) first-order duals do it at a
// fraction of the cost.
template <int N, bool kHessian>
void agent_flow(const model::AgentModel& agent, double h, Integrator integrator, TeamProblem::AgentFlow& f) {
  using D = std::conditional_t<kHessian, model::Dual2T<N>, model::Dual1T<N>>;
  constexpr int m = model::kPoseDim;
  constexpr int n = N - m + 2;  // the agent's dof
  // local AD index -> index in [q; u]
  std::array<int, N> global;
  for (int v = 0; v < N; ++v) global[v] = v < n - 2 ? v + 2 : n + (v - (n - 2));
  std::array<D, n> q, k1, k2, k3, k4, tmp, next;
  std::array<D, m> u;
  q[0] = D(f.q(0), N);
  q[1] = D(f.q(1), N);
  for (int i = 2; i < n; ++i) q[i] = D::variable(f.q(i), i - 2, N);
  for (int i = 0; i < m; ++i) u[i] = D::variable(f.u(i), n - 2 + i, N);
  pseudo_inverse_rate(agent, q.data(), u.data(), k1.data());
  if (integrator == Integrator::euler) {
    for (int i = 0; i < n; ++i) next[i] = q[i] + h * k1[i];
  } else {
    for (int i = 0; i < n; ++i) tmp[i] = q[i] + (0.5 * h) * k1[i];
    pseudo_inverse_rate(agent, tmp.data(), u.data(), k2.data());
    for (int i = 0; i < n; ++i) tmp[i] = q[i] + (0.5 * h) * k2[i];
    pseudo_inverse_rate(agent, tmp.data(), u.data(), k3.data());
    for (int i = 0; i < n; ++i) tmp[i] = q[i] + h * k3[i];
    pseudo_inverse_rate(agent, tmp.data(), u.data(), k4.data());
    for (int i = 0; i < n; ++i) next[i] = q[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  f.next_jac.setZero();
  f.rate_jac.setZero();
  f.next_jac(0, 0) = 1.0;  // d xB+ / d xB, d yB+ / d yB
  f.next_jac(1, 1) = 1.0;
  for (int i = 0; i < n; ++i) {
    f.next(i) = next[i].value();
    f.rate(i) = k1[i].value();
    for (int v = 0; v < N; ++v) {
      f.next_jac(i, global[v]) += next[i].gradient()(v);
      f.rate_jac(i, global[v]) = k1[i].gradient()(v);
    }
    if constexpr (kHessian) {
      f.next_hess[i].setZero();
      f.rate_hess[i].setZero();
      for (int v = 0; v < N; ++v)
        for (int w = 0; w < N; ++w) {
          f.next_hess[i](global[v], global[w]) = next[i].hessian()(v, w);
          f.rate_hess[i](global[v], global[w]) = k1[i].hessian()(v, w);
        }
    }
  }
}

template <bool kHessian>
void dispatch_flow(const model::AgentModel& agent, double h, Integrator integrator, TeamProblem::AgentFlow& f) {
  switch (agent.links() + 6) {
    case 7: return agent_flow<7, kHessian>(agent, h, integrator, f);
    case 8: return agent_flow<8, kHessian>(agent, h, integrator, f);
    case 9: return agent_flow<9, kHessian>(agent, h, integrator, f);
    case 10: return agent_flow<10, kHessian>(agent, h, integrator, f);
    case 11: return agent_flow<11, kHessian>(agent, h, integrator, f);
    case 12: return agent_flow<12, kHessian>(agent, h, integrator, f);
    default:
      static_assert(limits::kMaxLinksCnmpc + 6 == 12, "the CNMPC's flow is instantiated for 1 to kMaxLinksCnmpc links");
      throw Error("TeamProblem: CNMPC supports arms of 1 to " + std::to_string(limits::kMaxLinksCnmpc) + " links, got " +
                  std::to_string(agent.links()));
  }
}

}  // namespace

TeamProblem::TeamProblem(TeamProblemConfig config) : config_(std::move(config)) {
  const int agents = static_cast<int>(config_.agents.size());
  if (agents < 1) throw Error("TeamProblem: needs at least one agent");
  if (config_.horizon < 1) throw Error("TeamProblem: horizon must be >= 1");
  nx_ = model::kPoseDim;
  for (const auto& a : config_.agents) {
    offsets_.push_back(nx_);
    nx_ += a.dof();
    if (a.links() > limits::kMaxLinksCnmpc)
      throw Error("TeamProblem: CNMPC supports arms of 1 to " + std::to_string(limits::kMaxLinksCnmpc) + " links");
  }
  check_size(config_.Q, nx_, "Q");
  check_size(config_.P, nx_, "P");
  check_size(config_.R, model::kPoseDim, "R");
  check_size(config_.twist_min, model::kPoseDim, "twist_min");
  check_size(config_.twist_max, model::kPoseDim, "twist_max");
  for (auto* list : {&config_.agent_goals, &config_.state_min, &config_.state_max, &config_.rate_min, &config_.rate_max})
    if (static_cast<int>(list->size()) != agents) throw Error("TeamProblem: per-agent vectors must have one entry per agent");
  for (int i = 0; i < agents; ++i)
    for (auto* v : {&config_.agent_goals[i], &config_.state_min[i], &config_.state_max[i], &config_.rate_min[i], &config_.rate_max[i]})
      check_size(*v, config_.agents[i].dof(), "an agent vector");
  if (!config_.obstacles.empty() && !(config_.object_radius_m > 0.0))
    throw Error("TeamProblem: obstacles need an object radius > 0");
  cache_.resize(config_.horizon + 1);
  for (auto& stage : cache_) {
    stage.resize(agents);
    for (int i = 0; i < agents; ++i) {
      const int n = config_.agents[i].dof(), v = n + model::kPoseDim;
      AgentFlow& f = stage[i];
      f.q = VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());  // never equal: first call computes
      f.u = VectorXd::Zero(model::kPoseDim);
      f.next.setZero(n);
      f.rate.setZero(n);
      f.next_jac.setZero(n, v);
      f.rate_jac.setZero(n, v);
      f.next_hess.assign(n, MatrixXd::Zero(v, v));
      f.rate_hess.assign(n, MatrixXd::Zero(v, v));
    }
  }
}

const TeamProblem::AgentFlow& TeamProblem::flow(int stage, int agent, const ocp::ConstVec& q, const ocp::ConstVec& u,
                                                bool hessians) const {
  AgentFlow& f = cache_[stage][agent];
  if (f.q == q && f.u == u && (f.has_hessians || !hessians)) return f;
  f.q = q;
  f.u = u;
  if (hessians) dispatch_flow<true>(config_.agents[agent], config_.sampling_time_s, config_.integrator, f);
  else dispatch_flow<false>(config_.agents[agent], config_.sampling_time_s, config_.integrator, f);
  f.has_hessians = hessians;
  return f;
}

VectorXd TeamProblem::joint_rates(int agent, const VectorXd& q, const VectorXd& twist) const {
  VectorXd w(config_.agents[agent].dof());
  pseudo_inverse_rate(config_.agents[agent], q.data(), twist.data(), w.data());
  return w;
}

int TeamProblem::constraint_dim(int stage) const {
  int rows = 0;
  if (stage < config_.horizon)
    for (const auto& a : config_.agents) rows += a.dof();
  if (stage >= 1) {
    rows += static_cast<int>(config_.obstacles.size() * config_.agents.size());
    if (config_.min_arm_manipulability > 0) rows += static_cast<int>(config_.agents.size());
  }
  return rows;
}

ocp::ConstraintBounds TeamProblem::constraint_bounds(int stage) const {
  ocp::ConstraintBounds b = ocp::ConstraintBounds::nonnegative(constraint_dim(stage));
  int r = 0;
  if (stage < config_.horizon)
    for (std::size_t i = 0; i < config_.agents.size(); ++i) {
      const int n = config_.agents[i].dof();
      b.lo.segment(r, n) = config_.rate_min[i];
      b.hi.segment(r, n) = config_.rate_max[i];
      r += n;
    }
  if (stage >= 1) {
    for (std::size_t o = 0; o < config_.obstacles.size() * config_.agents.size(); ++o, ++r) b.soft[r] = config_.soft.obstacles;
    if (config_.min_arm_manipulability > 0)
      for (std::size_t i = 0; i < config_.agents.size(); ++i) b.lo(r++) = config_.min_arm_manipulability;
  }
  return b;
}

void TeamProblem::state_bounds(int, VectorXd& lo, VectorXd& hi) const {
  lo.setConstant(nx_, -kInf);
  hi.setConstant(nx_, kInf);
  for (std::size_t i = 0; i < config_.agents.size(); ++i) {
    lo.segment(offsets_[i], config_.agents[i].dof()) = config_.state_min[i];
    hi.segment(offsets_[i], config_.agents[i].dof()) = config_.state_max[i];
  }
}

void TeamProblem::input_bounds(int, VectorXd& lo, VectorXd& hi) const {
  lo = config_.twist_min;
  hi = config_.twist_max;
}

void TeamProblem::evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageValues& out) const {
  const bool terminal = stage == config_.horizon;
  constexpr int m = model::kPoseDim;
  const VectorXd& w = terminal ? config_.P : config_.Q;
  out.cost = 0.0;
  auto add_cost = [&](int o, int n, const auto& goal) {  // |x_seg - goal|^2_w over one segment of the state
    const auto e = x.segment(o, n) - goal;
    out.cost += e.dot(w.segment(o, n).cwiseProduct(e));
    out.cost_grad.segment(o, n) = 2.0 * w.segment(o, n).cwiseProduct(e);
  };
  add_cost(0, m, config_.object_goal);
  for (std::size_t i = 0; i < config_.agents.size(); ++i) add_cost(offsets_[i], config_.agents[i].dof(), config_.agent_goals[i]);
  out.g_jac.setZero();
  int r = 0;
  if (!terminal) {
    out.cost += u.dot(config_.R.cwiseProduct(u));
    out.cost_grad.tail(m) = 2.0 * config_.R.cwiseProduct(u);
    out.next.head(m) = x.head(m) + config_.sampling_time_s * u;
    out.next_x.setZero();
    out.next_u.setZero();
    out.next_x.topLeftCorner(m, m).setIdentity();
    out.next_u.topRows(m).diagonal().setConstant(config_.sampling_time_s);
    for (std::size_t i = 0; i < config_.agents.size(); ++i) {
      const int n = config_.agents[i].dof(), o = offsets_[i];
      const AgentFlow& f = flow(stage, static_cast<int>(i), x.segment(o, n), u, false);
      out.next.segment(o, n) = f.next;
      out.next_x.block(o, o, n, n) = f.next_jac.leftCols(n);
      out.next_u.middleRows(o, n) = f.next_jac.rightCols(m);
      out.g.segment(r, n) = f.rate;
      out.g_jac.block(r, o, n, n) = f.rate_jac.leftCols(n);
      out.g_jac.block(r, nx_, n, m) = f.rate_jac.rightCols(m);
      r += n;
    }
  }
  if (stage == 0) return;
  for (std::size_t i = 0; i < config_.agents.size(); ++i) {  // every agent's implied object, as the plant checks
    const int n = config_.agents[i].dof(), o = offsets_[i];
    const model::Pose5 pose = config_.agents[i].object_pose(x.segment(o, n));
    PoseJacobian jac(model::kPoseDim, n);
    config_.agents[i].object_pose_jacobian(x.segment(o, n), jac);
    for (const auto& obstacle : config_.obstacles) {
      const auto sv = model::object_obstacle_function(pose.head<3>(), config_.object_radius_m, obstacle);
      out.g(r) = sv.value;
      out.g_jac.row(r).segment(o, n).noalias() = sv.gradient.transpose() * jac.topRows<3>();
      ++r;
    }
  }
  if (config_.min_arm_manipulability > 0)
    for (std::size_t i = 0; i < config_.agents.size(); ++i, ++r) {
      const int n = config_.agents[i].dof(), o = offsets_[i];
      DofVector grad(n);
      DofMatrix hess(n, n);
      config_.agents[i].arm_manipulability_derivatives(x.segment(o, n), grad, hess);
      out.g(r) = config_.agents[i].arm_manipulability(x.segment(o, n));
      out.g_jac.row(r).segment(o, n) = grad.transpose();
    }
}

void TeamProblem::lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, double sigma,
                                     const ocp::ConstVec& lambda, const ocp::ConstVec& mu, MatrixXd& hess) const {
  const bool terminal = stage == config_.horizon;
  constexpr int m = model::kPoseDim;
  hess.setZero();
  hess.topLeftCorner(nx_, nx_).diagonal() = 2.0 * sigma * (terminal ? config_.P : config_.Q);
  int r = 0;
  if (!terminal) {
    hess.bottomRightCorner(m, m).diagonal() = 2.0 * sigma * config_.R;
    for (std::size_t i = 0; i < config_.agents.size(); ++i) {
      const int n = config_.agents[i].dof(), o = offsets_[i];
      // the flow's second derivatives only where a multiplier weighs them (a Gauss-Newton call passes none)
      const bool weighted = !lambda.segment(o, n).isZero(0.0) || !mu.segment(r, n).isZero(0.0);
      if (weighted) {
        const AgentFlow& f = flow(stage, static_cast<int>(i), x.segment(o, n), u, true);
        FlowMatrix local = FlowMatrix::Zero(n + m, n + m);  // over [q_i; u]
        for (int c = 0; c < n; ++c) local += lambda(o + c) * f.next_hess[c] + mu(r + c) * f.rate_hess[c];
        hess.block(o, o, n, n) += local.topLeftCorner(n, n);
        hess.block(o, nx_, n, m) += local.topRightCorner(n, m);
        hess.block(nx_, o, m, n) += local.bottomLeftCorner(m, n);
        hess.bottomRightCorner(m, m) += local.bottomRightCorner(m, m);
      }
      r += n;
    }
  }
  if (stage == 0) return;
  for (std::size_t i = 0; i < config_.agents.size(); ++i) {
    const int n = config_.agents[i].dof(), o = offsets_[i];
    const int rows = static_cast<int>(config_.obstacles.size());
    if (rows == 0 || mu.segment(r, rows).isZero(0.0)) {
      r += rows;
      continue;
    }
    const model::Pose5 pose = config_.agents[i].object_pose(x.segment(o, n));
    PoseJacobian jac(model::kPoseDim, n);
    DofMatrix pose_hess(n, n);
    config_.agents[i].object_pose_jacobian(x.segment(o, n), jac);
    model::Pose5 weights = model::Pose5::Zero();
    for (const auto& obstacle : config_.obstacles) {
      const auto sv = model::object_obstacle_function(pose.head<3>(), config_.object_radius_m, obstacle);
      const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxDof> hj = sv.hessian * jac.topRows<3>();
      hess.block(o, o, n, n).noalias() += mu(r) * jac.topRows<3>().transpose() * hj;
      weights.head<3>() += mu(r) * sv.gradient;
      ++r;
    }
    config_.agents[i].object_pose_hessian(x.segment(o, n), weights, pose_hess);
    hess.block(o, o, n, n) += pose_hess;
  }
  if (config_.min_arm_manipulability > 0)
    for (std::size_t i = 0; i < config_.agents.size(); ++i, ++r) {
      if (mu(r) == 0.0) continue;
      const int n = config_.agents[i].dof(), o = offsets_[i];
      DofVector grad(n);
      DofMatrix h(n, n);
      config_.agents[i].arm_manipulability_derivatives(x.segment(o, n), grad, h);
      hess.block(o, o, n, n) += mu(r) * h;
    }
}

}  // namespace coop::control
