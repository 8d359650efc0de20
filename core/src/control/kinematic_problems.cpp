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

AgentProblem::AgentProblem(AgentProblemConfig config)
    : config_(std::move(config)), n_(config_.model.dof()), constraints_({{&config_.model, 0}}) {
  for (const auto& [v, name] : {std::pair<const VectorXd&, const char*>{config_.goal, "goal"}, {config_.Q, "Q"},
                                {config_.P, "P"}, {config_.R, "R"}, {config_.state_min, "state_min"},
                                {config_.state_max, "state_max"}, {config_.input_min, "input_min"},
                                {config_.input_max, "input_max"}})
    check_size(v, n_, name);
  if (config_.horizon < 1) throw Error("AgentProblem: horizon must be >= 1");
  if (!(config_.sampling_time_s > 0)) throw Error("AgentProblem: sampling time must be > 0");
  if (!config_.obstacles.empty() && !(config_.object_radius_m > 0.0))
    throw Error("AgentProblem: obstacles need an object radius > 0");
  // the rows of every stage k >= 1, in this order (x_0 is the measurement: no rows)
  constraints_.add(0, std::make_unique<ObjectObstacleTerm>(config_.obstacles, config_.object_radius_m, config_.soft.obstacles));
  if (config_.min_arm_manipulability > 0)
    constraints_.add(0, std::make_unique<ArmSingularityTerm>(config_.min_arm_manipulability));
  if (config_.follower)
    coupling_ = constraints_.add(0, std::make_unique<CouplingTerm>(config_.coupling, config_.soft.coupling, config_.horizon));
  if (!config_.obstacles.empty() || config_.follower) constraints_.add_pose_chain(0);
  if (config_.bound) {
    agent_agent_ = constraints_.add(
        0, std::make_unique<AgentAgentTerm>(*config_.bound, config_.higher_ranked_bounds, config_.horizon));
    constraints_.add(0, std::make_unique<AgentObstacleTerm>(*config_.bound, config_.obstacles, config_.soft.obstacles));
  }
}

AgentProblem::AgentProblem(const AgentProblem& other) : AgentProblem(other.config_) {
  if (coupling_) coupling_->set_leader_plan(other.coupling_->leader_plan());
  if (agent_agent_) agent_agent_->set_other_bases(other.agent_agent_->other_bases());
}

void AgentProblem::set_leader_plan(const std::vector<model::Pose5>& poses) {
  if (!coupling_) throw Error("AgentProblem: a leader's plan for an agent that is not a follower");
  try {
    coupling_->set_leader_plan(poses);
  } catch (const Error& e) {
    throw Error(std::string("AgentProblem: ") + e.what());
  }
  ++plan_version_;
}

void AgentProblem::refresh_parameter_rows(int stage, const ocp::ConstVec& x, ocp::StageData&, ocp::StageValues& out) const {
  if (stage > 0) constraints_.refresh(stage, x, 0, out.g);
}

void AgentProblem::set_higher_ranked_bases(const std::vector<std::vector<Eigen::Vector3d>>& bases) {
  if (!agent_agent_) {
    if (!bases.empty())
      throw Error("AgentProblem: " + std::to_string(bases.size()) + " higher-ranked trajectories, expected 0");
    return;
  }
  try {
    agent_agent_->set_other_bases(bases);
  } catch (const Error& e) {
    throw Error(std::string("AgentProblem: ") + e.what());
  }
  ++bases_version_;
}

int AgentProblem::constraint_dim(int stage) const { return stage == 0 ? 0 : constraints_.rows(); }

ocp::ConstraintBounds AgentProblem::constraint_bounds(int stage) const {
  ocp::ConstraintBounds b = ocp::ConstraintBounds::nonnegative(constraint_dim(stage));
  if (stage > 0) constraints_.bounds(b, 0);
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

void AgentProblem::evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageData&,
                            ocp::StageValues& out) const {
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
  constraints_.evaluate(stage, x, 0, out.g, out.g_jac);
}

void AgentProblem::lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec&, double sigma,
                                      const ocp::ConstVec&, const ocp::ConstVec& mu, ocp::StageData&,
                                      MatrixXd& hess) const {
  const bool terminal = stage == config_.horizon;
  hess.setZero();
  hess.topLeftCorner(n_, n_).diagonal() = 2.0 * sigma * (terminal ? config_.P : config_.Q);
  if (!terminal) hess.bottomRightCorner(n_, n_).diagonal() = 2.0 * sigma * config_.R;
  if (stage == 0) return;
  constraints_.add_hessian(stage, x, mu, hess.topLeftCorner(n_, n_));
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
  // the rows of every stage k >= 1 after the joint-rate rows: every agent's implied object against the
  // obstacles (as the plant is judged), then every agent's singularity
  std::vector<StageConstraints::Slice> slices;
  for (int i = 0; i < agents; ++i) slices.push_back({&config_.agents[i], offsets_[i]});
  constraints_ = std::make_unique<StageConstraints>(std::move(slices));
  for (int i = 0; i < agents; ++i)
    if (constraints_->add(i, std::make_unique<ObjectObstacleTerm>(config_.obstacles, config_.object_radius_m,
                                                                  config_.soft.obstacles)))
      constraints_->add_pose_chain(i);
  if (config_.min_arm_manipulability > 0)
    for (int i = 0; i < agents; ++i)
      constraints_->add(i, std::make_unique<ArmSingularityTerm>(config_.min_arm_manipulability));
}

std::unique_ptr<ocp::StageData> TeamProblem::make_data(int) const {
  auto data = std::make_unique<StageData>();
  for (const auto& agent : config_.agents) {
    const int n = agent.dof(), v = n + model::kPoseDim;
    AgentFlow f;
    f.q = VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());  // never equal: first call computes
    f.u = VectorXd::Zero(model::kPoseDim);
    f.next.setZero(n);
    f.rate.setZero(n);
    f.next_jac.setZero(n, v);
    f.rate_jac.setZero(n, v);
    f.next_hess.assign(n, MatrixXd::Zero(v, v));
    f.rate_hess.assign(n, MatrixXd::Zero(v, v));
    data->flows.push_back(std::move(f));
  }
  return data;
}

const TeamProblem::AgentFlow& TeamProblem::flow(ocp::StageData& data, int agent, const ocp::ConstVec& q,
                                                const ocp::ConstVec& u, bool hessians) const {
  AgentFlow& f = static_cast<StageData&>(data).flows.at(agent);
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
  if (stage >= 1) rows += constraints_->rows();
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
  if (stage >= 1) constraints_->bounds(b, r);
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

void TeamProblem::evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageData& data,
                           ocp::StageValues& out) const {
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
      const AgentFlow& f = flow(data, static_cast<int>(i), x.segment(o, n), u, false);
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
  constraints_->evaluate(stage, x, r, out.g, out.g_jac);
}

void TeamProblem::lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, double sigma,
                                     const ocp::ConstVec& lambda, const ocp::ConstVec& mu, ocp::StageData& data,
                                     MatrixXd& hess) const {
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
        const AgentFlow& f = flow(data, static_cast<int>(i), x.segment(o, n), u, true);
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
  constraints_->add_hessian(stage, x, mu.segment(r, constraints_->rows()), hess.topLeftCorner(nx_, nx_));
}

}  // namespace coop::control
