#include "coop/control/kinematic_problems.hpp"

#include "coop/control/terminal_cost.hpp"

#include <array>
#include <limits>
#include <type_traits>
#include <utility>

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
using FlowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof + 2 * model::kPoseDim,
                                 kMaxDof + 2 * model::kPoseDim>;

void check_size(const VectorXd& v, int n, const char* what) {
  if (v.size() != n) throw Error(std::string("kinematic OCP: ") + what + " has " + std::to_string(v.size()) +
                                 " entries, expected " + std::to_string(n));
}

}  // namespace

// ------------------------------------------------------------------------------------------------ agent

AgentProblem::AgentProblem(AgentProblemConfig config)
    : config_(std::move(config)), n_(config_.model.dof()), constraints_({{&config_.model, 0}}), first_step_s_(config_.sampling_time_s) {
  if (config_.order != 1 && config_.order != 2) throw Error("AgentProblem: order must be 1 (q' = u) or 2 (q'' = u)");
  for (const auto& [v, name] : {std::pair<const VectorXd&, const char*>{config_.goal, "goal"}, {config_.R, "R"},
                                {config_.state_min, "state_min"}, {config_.state_max, "state_max"},
                                {config_.input_min, "input_min"}, {config_.input_max, "input_max"}})
    check_size(v, n_, name);
  check_size(config_.Q, config_.order * n_, "Q");
  check_size(config_.P, config_.order * n_, "P");
  if (config_.horizon < 1) throw Error("AgentProblem: horizon must be >= 1");
  if (!(config_.sampling_time_s > 0)) throw Error("AgentProblem: sampling time must be > 0");
  if (!config_.obstacles.empty() && !(config_.object_radius_m > 0.0))
    throw Error("AgentProblem: obstacles need an object radius > 0");
  if (config_.torque_rows && (config_.order != 2 || config_.torque_rows->rows() != n_))
    throw Error("AgentProblem: torque rows need order 2 and one limit per joint");
  check_terminal_weight(config_.terminal_weight, config_.order * n_, "AgentProblem");
  if (!config_.follower_rates.empty()) {
    if (config_.order != 1 || config_.follower)
      throw Error("AgentProblem: follower-rate rows are for an order-1 leader (its input is its joint rates)");
    follower_rates_.emplace(config_.model, config_.follower_rates);
  }
  goal_state_.setZero(config_.order * n_);
  goal_state_.head(n_) = config_.goal;
  // the rows of every stage k >= 1, in this order (x_0 is the measurement: no rows)
  constraints_.add(0, std::make_unique<ObjectObstacleTerm>(config_.obstacles, config_.object_radius_m, config_.soft.obstacles));
  if (config_.min_arm_manipulability > 0)
    constraints_.add(0, std::make_unique<ArmSingularityTerm>(config_.min_arm_manipulability));
  if (config_.follower)
    coupling_ = constraints_.add(0, std::make_unique<CouplingTerm>(config_.coupling, config_.soft.coupling, config_.horizon, config_.coupled_plans));
  if (!config_.obstacles.empty() || config_.follower) constraints_.add_pose_chain(0);
  if (config_.bound) {
    agent_agent_ = constraints_.add(
        0, std::make_unique<AgentAgentTerm>(*config_.bound, config_.higher_ranked_bounds, config_.horizon));
    constraints_.add(0, std::make_unique<AgentObstacleTerm>(*config_.bound, config_.obstacles, config_.soft.obstacles));
  }
}

AgentProblem::AgentProblem(const AgentProblem& other) : AgentProblem(other.config_) {
  if (coupling_)
    for (int j = 0; j < coupling_->plan_count(); ++j) coupling_->set_plan(j, other.coupling_->plan(j));
  leader_velocities_ = other.leader_velocities_;
  if (agent_agent_) agent_agent_->set_other_bases(other.agent_agent_->other_bases());
  set_first_step(other.first_step_s_);
}

namespace {

void check_first_step(const char* who, double step_s, double sampling_time_s) {
  if (!(step_s > 0.0 && step_s <= sampling_time_s))
    throw Error(std::string(who) + ": the first step must be in (0, the sampling time " + std::to_string(sampling_time_s) + " s], got " +
                std::to_string(step_s) + " s");
}

}  // namespace

void AgentProblem::set_first_step(double step_s) {
  check_first_step("AgentProblem", step_s, config_.sampling_time_s);
  first_step_s_ = step_s;
}

void AgentProblem::set_leader_plan(const std::vector<model::Pose5>& poses, const std::vector<model::Pose5>& velocities) {
  if (!coupling_) throw Error("AgentProblem: a leader's plan for an agent that is not a follower");
  const std::size_t expected = config_.order == 2 ? static_cast<std::size_t>(config_.horizon + 1) : 0;
  if (velocities.size() != expected)
    throw Error("AgentProblem: the leader's plan has " + std::to_string(velocities.size()) + " object velocities, expected " + std::to_string(expected));
  for (const auto& v : velocities)
    if (!v.allFinite()) throw Error("AgentProblem: the leader's object velocities must be finite");
  try {
    coupling_->set_plan(0, poses);
  } catch (const Error& e) {
    throw Error(std::string("AgentProblem: ") + e.what());
  }
  leader_velocities_ = velocities;
  ++plan_version_;
}

void AgentProblem::set_coupled_plan(int which, const std::vector<model::Pose5>& poses) {
  if (!coupling_) throw Error("AgentProblem: a coupled plan for an agent that is not a follower");
  if (which < 1) throw Error("AgentProblem: coupled plan 0 is the leader's (set_leader_plan)");
  try {
    coupling_->set_plan(which, poses);
  } catch (const Error& e) {
    throw Error(std::string("AgentProblem: ") + e.what());
  }
  ++plan_version_;
}

namespace {

// an order-2 follower's velocity coupling J(q) q' - v_o1 (5) and, optionally, its Jacobian in [q; q']
void velocity_coupling(const model::AgentModel& model, const ocp::ConstVec& x, const model::Pose5& leader, Eigen::Ref<VectorXd> g,
                       Eigen::Ref<MatrixXd> jacobian, bool with_jacobian) {
  const int n = model.dof();
  MatrixXd j(model::kPoseDim, n);
  model.object_pose_jacobian(x.head(n), j);
  g = j * x.segment(n, n) - leader;
  if (!with_jacobian) return;
  MatrixXd rate(model::kPoseDim, n);  // d(J q')/dq: row c is (H_c q')^T
  model.object_pose_jacobian_rate(x.head(n), x.segment(n, n), rate);
  jacobian.leftCols(n) = rate;
  jacobian.middleCols(n, n) = j;
}

}  // namespace

void AgentProblem::refresh_parameter_rows(int stage, const ocp::ConstVec& x, ocp::StageData&, ocp::StageValues& out) const {
  if (stage == 0) return;
  const int v = velocity_coupling_rows();
  if (v > 0) {
    MatrixXd unused;
    velocity_coupling(config_.model, x, leader_velocities_.at(stage), out.g.head(v), unused, false);
  }
  constraints_.refresh(stage, x, v, out.g);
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

int AgentProblem::constraint_dim(int stage) const {
  return (stage == 0 ? 0 : velocity_coupling_rows() + constraints_.rows()) + torque_rows(stage) + follower_rate_rows(stage);
}

ocp::ConstraintBounds AgentProblem::constraint_bounds(int stage) const {
  ocp::ConstraintBounds b = ocp::ConstraintBounds::nonnegative(constraint_dim(stage));
  if (const int t = torque_rows(stage); t > 0) {
    b.lo.tail(t) = config_.torque_rows->torque_min();
    b.hi.tail(t) = config_.torque_rows->torque_max();
  }
  if (const int f = follower_rate_rows(stage); f > 0) {
    int row = constraint_dim(stage) - f;
    for (const FollowerRates& follower : config_.follower_rates) {
      const auto nj = follower.rate_min.size();
      b.lo.segment(row, nj) = follower.rate_min;
      b.hi.segment(row, nj) = follower.rate_max;
      row += static_cast<int>(nj);
    }
    tighten_hard_rows(b, constraint_dim(stage) - f, f);
  }
  if (stage == 0) return b;
  const int v = velocity_coupling_rows();
  for (int c = 0; c < v; ++c) {
    const double eps = c < 3 ? config_.velocity_coupling.position_m : config_.velocity_coupling.angle_rad;
    b.lo(c) = -eps;
    b.hi(c) = eps;
    b.soft[c] = config_.soft.coupling;
  }
  tighten_hard_rows(b, 0, v);
  constraints_.bounds(b, v);
  return b;
}

void AgentProblem::state_bounds(int, VectorXd& lo, VectorXd& hi) const {
  lo.setConstant(state_dim(), -kInf);
  hi.setConstant(state_dim(), kInf);
  lo.head(n_) = config_.state_min;  // order 2: the rates are unbounded (5.1.2 has no velocity bound)
  hi.head(n_) = config_.state_max;
}

void AgentProblem::input_bounds(int, VectorXd& lo, VectorXd& hi) const {
  lo = config_.input_min;
  hi = config_.input_max;
}

void AgentProblem::evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageData&,
                            ocp::StageValues& out) const {
  const bool terminal = stage == config_.horizon;
  const double h = stage == 0 ? first_step_s_ : config_.sampling_time_s;
  const VectorXd& w = terminal ? config_.P : config_.Q;
  // |x - [q_des; 0]|^2_w, without temporaries (a stage evaluation allocates nothing)
  if (terminal && config_.terminal_weight.size() > 0) {
    out.cost = terminal_weight_cost(config_.terminal_weight, x, goal_state_, out.cost_grad.head(state_dim()));
  } else {
    const auto e = x - goal_state_;
    out.cost = e.dot(w.cwiseProduct(e));
    out.cost_grad.head(state_dim()) = 2.0 * w.cwiseProduct(e);
  }
  if (!terminal) {
    out.next_x.setIdentity();
    if (config_.order == 1) {
      out.next = x + h * u;
      out.next_u.setIdentity();
      out.next_u *= h;
    } else {  // q+ = q + h q' + h^2/2 u, q'+ = q' + h u
      out.next.head(n_) = x.head(n_) + h * x.tail(n_) + (0.5 * h * h) * u;
      out.next.tail(n_) = x.tail(n_) + h * u;
      out.next_x.topRightCorner(n_, n_).diagonal().setConstant(h);
      out.next_u.setZero();
      out.next_u.topRows(n_).diagonal().setConstant(0.5 * h * h);
      out.next_u.bottomRows(n_).diagonal().setConstant(h);
    }
    out.cost += u.dot(config_.R.cwiseProduct(u));
    out.cost_grad.tail(n_) = 2.0 * config_.R.cwiseProduct(u);
  }
  if (constraint_dim(stage) == 0) return;
  out.g_jac.setZero();
  if (const int t = torque_rows(stage); t > 0) {
    const int r = constraint_dim(stage) - t;
    config_.torque_rows->evaluate(x.head(n_), x.tail(n_), u, out.g.tail(t), out.g_jac.block(r, 0, t, n_), out.g_jac.block(r, n_, t, n_),
                                  out.g_jac.block(r, 2 * n_, t, n_));
  }
  if (const int f = follower_rate_rows(stage); f > 0) {
    const int r = constraint_dim(stage) - f;
    follower_rates_->evaluate(x, u, out.g.tail(f), out.g_jac.block(r, 0, f, n_), out.g_jac.block(r, n_, f, n_));
  }
  if (stage == 0) return;
  const int v = velocity_coupling_rows();
  if (v > 0) velocity_coupling(config_.model, x, leader_velocities_.at(stage), out.g.head(v), out.g_jac.topRows(v), true);
  constraints_.evaluate(stage, x, v, out.g, out.g_jac);
}

void AgentProblem::lagrangian_hessian(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, double sigma,
                                      const ocp::ConstVec&, const ocp::ConstVec& mu, ocp::StageData&,
                                      MatrixXd& hess) const {
  const bool terminal = stage == config_.horizon;
  const int nx = state_dim();
  hess.setZero();
  if (terminal && config_.terminal_weight.size() > 0) hess.topLeftCorner(nx, nx) = (2.0 * sigma) * config_.terminal_weight;
  else hess.topLeftCorner(nx, nx).diagonal() = 2.0 * sigma * (terminal ? config_.P : config_.Q);
  if (!terminal) hess.bottomRightCorner(n_, n_).diagonal() = 2.0 * sigma * config_.R;
  if (const int f = follower_rate_rows(stage); f > 0) follower_rates_->add_hessian(x, u, mu.tail(f), hess);
  if (stage == 0) return;
  const int v = velocity_coupling_rows();
  if (v > 0 && !mu.head(v).isZero(0.0)) {
    // sum_c mu_c d^2 (J(q) q')_c: d/dq d/dq' is sum_c mu_c H_c; d^2/dq^2 is sum_c mu_c sum_j q'_j d^2 J_cj / dq^2
    // (third derivatives of k, by second-order AD of J)
    const model::Pose5 weights = mu.head(v);
    MatrixXd cross(n_, n_);
    config_.model.object_pose_hessian(x.head(n_), weights, cross);
    hess.block(0, n_, n_, n_) += cross;
    hess.block(n_, 0, n_, n_) += cross;
    std::array<model::Dual2, model::Dual2::kMaxInputs> q;
    std::array<model::Dual2, model::kPoseDim * model::Dual2::kMaxInputs> jac;
    for (int i = 0; i < n_; ++i) q[i] = model::Dual2::variable(x(i), i, n_);
    config_.model.object_pose_jacobian_generic(q.data(), jac.data());
    for (int c = 0; c < v; ++c)
      for (int j = 0; j < n_; ++j) {
        const double f = weights(c) * x(n_ + j);
        if (f != 0.0) hess.topLeftCorner(n_, n_) += f * jac[j * model::kPoseDim + c].hessian();
      }
  }
  constraints_.add_hessian(stage, x, mu.segment(v, constraints_.rows()), hess.topLeftCorner(n_, n_));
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
      for (int k = 0; k < n; ++k) model::add_product(acc, j(r, k), j(c, k));
      g[r][c] = acc;
      g[c][r] = acc;
    }
  S mu[m];
  for (int r = 0; r < m; ++r) mu[r] = u[r];
  for (int p = 0; p < m; ++p) {
    const S inv = reciprocal(g[p][p]);
    for (int r = p + 1; r < m; ++r) {
      const S f = g[r][p] * inv;
      for (int c = p; c < m; ++c) model::subtract_product(g[r][c], f, g[p][c]);
      model::subtract_product(mu[r], f, mu[p]);
    }
  }
  for (int r = m - 1; r >= 0; --r) {
    S acc = mu[r];
    for (int c = r + 1; c < m; ++c) model::subtract_product(acc, g[r][c], mu[c]);
    mu[r] = acc * reciprocal(g[r][r]);
  }
  for (int k = 0; k < n; ++k) {
    S acc = zero;
    for (int r = 0; r < m; ++r) model::add_product(acc, j(r, k), mu[r]);
    w[k] = acc;
  }
}

// Phi over one step h (RK4 or Euler) of q' = J^+(q) w(t) and the rate J^+(q) w(0), with exact first (and,
// kHessian, second) derivatives with respect to the flow's inputs. The kinematic CNMPC's twist is the input,
// w = u (inputs [q; u]); the dynamic CNMPC's grows over the step from the object's velocity, w(t) = v + t u
// (kAccelerating, inputs [q; v; u]). J does not depend on the base position (xB, yB), so the AD runs over
// [psiB, a_1..a_m, (v,) u] only, N = m + 6 (+ 5) inputs, and xB, yB enter as constants with an identity
// derivative of Phi. Without the Hessians (evaluate(), Gauss-Newton) first-order duals do it at a fraction
// of the cost.
template <int N, bool kHessian, bool kAccelerating>
void agent_flow(const model::AgentModel& agent, double h, Integrator integrator, TeamProblem::AgentFlow& f) {
  using D = std::conditional_t<kHessian, model::Dual2T<N>, model::Dual1T<N>>;
  constexpr int m = model::kPoseDim;
  constexpr int twists = kAccelerating ? 2 : 1;
  constexpr int n = N - twists * m + 2;  // the agent's dof
  // local AD index -> index in the flow's inputs [q; (v;) u]
  std::array<int, N> global;
  for (int v = 0; v < N; ++v) global[v] = v < n - 2 ? v + 2 : n + (v - (n - 2));
  std::array<D, n> q, k1, k2, k3, k4, tmp, next;
  std::array<D, m> w0, w_half, w_end;  // the twist at t = 0, h/2, h
  q[0] = D(f.q(0), N);
  q[1] = D(f.q(1), N);
  for (int i = 2; i < n; ++i) q[i] = D::variable(f.q(i), i - 2, N);
  for (int i = 0; i < m; ++i) {
    if constexpr (kAccelerating) {
      const D v = D::variable(f.v(i), n - 2 + i, N), u = D::variable(f.u(i), n - 2 + m + i, N);
      w0[i] = v;
      w_half[i] = v + (0.5 * h) * u;
      w_end[i] = v + h * u;
    } else {
      w0[i] = w_half[i] = w_end[i] = D::variable(f.u(i), n - 2 + i, N);
    }
  }
  pseudo_inverse_rate(agent, q.data(), w0.data(), k1.data());
  if (integrator == Integrator::euler) {
    for (int i = 0; i < n; ++i) next[i] = q[i] + h * k1[i];
  } else {
    for (int i = 0; i < n; ++i) tmp[i] = q[i] + (0.5 * h) * k1[i];
    pseudo_inverse_rate(agent, tmp.data(), w_half.data(), k2.data());
    for (int i = 0; i < n; ++i) tmp[i] = q[i] + (0.5 * h) * k2[i];
    pseudo_inverse_rate(agent, tmp.data(), w_half.data(), k3.data());
    for (int i = 0; i < n; ++i) tmp[i] = q[i] + h * k3[i];
    pseudo_inverse_rate(agent, tmp.data(), w_end.data(), k4.data());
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

template <bool kHessian, bool kAccelerating, int... kLinks>
void dispatch_links(int links, const model::AgentModel& agent, double h, Integrator integrator, TeamProblem::AgentFlow& f,
                    std::integer_sequence<int, kLinks...>) {
  constexpr int twists = kAccelerating ? 2 : 1;
  const bool found = ((links == kLinks + 1 ? (agent_flow<kLinks + 1 + 1 + twists * model::kPoseDim, kHessian, kAccelerating>(agent, h, integrator, f), true)
                                           : false) || ...);
  if (!found)
    throw Error("TeamProblem: CNMPC supports arms of 1 to " + std::to_string(limits::kMaxLinksCnmpc) + " links, got " + std::to_string(links));
}

template <bool kHessian>
void dispatch_flow(const model::AgentModel& agent, double h, Integrator integrator, bool accelerating, TeamProblem::AgentFlow& f) {
  // N = m + 1 (psiB and the joints) + 5 per twist input: instantiated for m = 1 .. kMaxLinksCnmpc
  const auto links = std::make_integer_sequence<int, limits::kMaxLinksCnmpc>{};
  if (accelerating) dispatch_links<kHessian, true>(agent.links(), agent, h, integrator, f, links);
  else dispatch_links<kHessian, false>(agent.links(), agent, h, integrator, f, links);
}

}  // namespace

TeamProblem::TeamProblem(TeamProblemConfig config) : config_(std::move(config)), first_step_s_(config_.sampling_time_s) {
  const int agents = static_cast<int>(config_.agents.size());
  if (agents < 1) throw Error("TeamProblem: needs at least one agent");
  if (config_.horizon < 1) throw Error("TeamProblem: horizon must be >= 1");
  if (config_.order != 1 && config_.order != 2) throw Error("TeamProblem: order must be 1 (twist input) or 2 (acceleration input)");
  nx_ = config_.order * model::kPoseDim;
  for (const auto& a : config_.agents) {
    offsets_.push_back(nx_);
    nx_ += a.dof();
    if (a.links() > limits::kMaxLinksCnmpc)
      throw Error("TeamProblem: CNMPC supports arms of 1 to " + std::to_string(limits::kMaxLinksCnmpc) + " links");
  }
  check_size(config_.Q, nx_, "Q");
  check_size(config_.P, nx_, "P");
  check_terminal_weight(config_.terminal_weight, nx_, "TeamProblem");
  check_size(config_.R, model::kPoseDim, "R");
  check_size(config_.input_min, model::kPoseDim, "input_min");
  check_size(config_.input_max, model::kPoseDim, "input_max");
  std::vector<std::vector<VectorXd>*> lists = {&config_.agent_goals, &config_.state_min, &config_.state_max};
  if (config_.order == 1) lists.insert(lists.end(), {&config_.rate_min, &config_.rate_max});
  else if (!config_.rate_min.empty() || !config_.rate_max.empty()) throw Error("TeamProblem: joint-rate rows are for order 1 only");
  for (auto* list : lists) {
    if (static_cast<int>(list->size()) != agents) throw Error("TeamProblem: per-agent vectors must have one entry per agent");
    for (int i = 0; i < agents; ++i) check_size((*list)[i], config_.agents[i].dof(), "an agent vector");
  }
  if (!config_.obstacles.empty() && !(config_.object_radius_m > 0.0))
    throw Error("TeamProblem: obstacles need an object radius > 0");
  if (!config_.torque_rows.empty()) {
    if (config_.order != 2 || static_cast<int>(config_.torque_rows.size()) != agents)
      throw Error("TeamProblem: torque rows need order 2 and one set per agent");
    for (int i = 0; i < agents; ++i)
      if (config_.torque_rows[i].rows() != config_.agents[i].dof()) throw Error("TeamProblem: torque rows need one limit per joint");
  }
  // the rows of every stage k >= 1 after the joint-rate rows: every agent's implied object against the
  // obstacles (as the plant is judged), then every agent's singularity
  goal_state_.setZero(nx_);  // the object at its goal (and at rest), every agent at its own
  goal_state_.head(model::kPoseDim) = config_.object_goal;
  for (int i = 0; i < agents; ++i) goal_state_.segment(offsets_[i], config_.agents[i].dof()) = config_.agent_goals[i];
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

std::vector<int> TeamProblem::state_blocks() const {
  std::vector<int> blocks = {config_.order * model::kPoseDim};
  for (const auto& a : config_.agents) blocks.push_back(a.dof());
  return blocks;
}

std::unique_ptr<ocp::StageData> TeamProblem::make_data(int) const {
  auto data = std::make_unique<StageData>();
  for (const auto& agent : config_.agents) {
    const int n = agent.dof(), v = n + config_.order * model::kPoseDim;
    AgentFlow f;
    f.q = VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());  // never equal: first call computes
    f.v = VectorXd::Zero(config_.order == 2 ? model::kPoseDim : 0);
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

void TeamProblem::set_first_step(double step_s) {
  check_first_step("TeamProblem", step_s, config_.sampling_time_s);
  first_step_s_ = step_s;
}

const TeamProblem::AgentFlow& TeamProblem::flow(ocp::StageData& data, int stage, int agent, const ocp::ConstVec& q, const ocp::ConstVec& v,
                                                const ocp::ConstVec& u, bool hessians) const {
  AgentFlow& f = static_cast<StageData&>(data).flows.at(agent);
  const double h = stage == 0 ? first_step_s_ : config_.sampling_time_s;
  if (f.q == q && f.v == v && f.u == u && f.step_s == h && (f.has_hessians || !hessians)) return f;
  f.q = q;
  f.v = v;
  f.u = u;
  f.step_s = h;
  const bool accelerating = config_.order == 2;
  if (hessians) dispatch_flow<true>(config_.agents[agent], h, config_.integrator, accelerating, f);
  else dispatch_flow<false>(config_.agents[agent], h, config_.integrator, accelerating, f);
  f.has_hessians = hessians;
  return f;
}

VectorXd TeamProblem::joint_rates(int agent, const VectorXd& q, const VectorXd& twist) const {
  VectorXd w(config_.agents[agent].dof());
  pseudo_inverse_rate(config_.agents[agent], q.data(), twist.data(), w.data());
  return w;
}

int TeamProblem::input_rows(int stage) const {
  int rows = 0;
  if (stage < config_.horizon && (config_.order == 1 || !config_.torque_rows.empty()))
    for (const auto& a : config_.agents) rows += a.dof();
  return rows;
}

int TeamProblem::constraint_dim(int stage) const { return input_rows(stage) + (stage >= 1 ? constraints_->rows() : 0); }

ocp::ConstraintBounds TeamProblem::constraint_bounds(int stage) const {
  ocp::ConstraintBounds b = ocp::ConstraintBounds::nonnegative(constraint_dim(stage));
  int r = 0;
  if (input_rows(stage) > 0)
    for (std::size_t i = 0; i < config_.agents.size(); ++i) {
      const int n = config_.agents[i].dof();
      b.lo.segment(r, n) = config_.order == 1 ? config_.rate_min[i] : config_.torque_rows[i].torque_min();
      b.hi.segment(r, n) = config_.order == 1 ? config_.rate_max[i] : config_.torque_rows[i].torque_max();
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
  lo = config_.input_min;
  hi = config_.input_max;
}

void TeamProblem::evaluate(int stage, const ocp::ConstVec& x, const ocp::ConstVec& u, ocp::StageData& data,
                           ocp::StageValues& out) const {
  const bool terminal = stage == config_.horizon;
  constexpr int m = model::kPoseDim;
  const bool accelerating = config_.order == 2;
  const double h = stage == 0 ? first_step_s_ : config_.sampling_time_s;
  const VectorXd& w = terminal ? config_.P : config_.Q;
  if (terminal && config_.terminal_weight.size() > 0) {
    out.cost = terminal_weight_cost(config_.terminal_weight, x, goal_state_, out.cost_grad.head(nx_));
  } else {  // |x - x_des|^2_w, without temporaries
    const auto e = x - goal_state_;
    out.cost = e.dot(w.cwiseProduct(e));
    out.cost_grad.head(nx_) = 2.0 * w.cwiseProduct(e);
  }
  out.g_jac.setZero();
  int r = 0;
  if (!terminal) {
    out.cost += u.dot(config_.R.cwiseProduct(u));
    out.cost_grad.tail(m) = 2.0 * config_.R.cwiseProduct(u);
    out.next_x.setZero();
    out.next_u.setZero();
    out.next_x.topLeftCorner(m, m).setIdentity();
    if (accelerating) {  // x_o+ = x_o + h v_o + h^2/2 u, v_o+ = v_o + h u
      out.next.head(m) = x.head(m) + h * x.segment(m, m) + (0.5 * h * h) * u;
      out.next.segment(m, m) = x.segment(m, m) + h * u;
      out.next_x.block(0, m, m, m).diagonal().setConstant(h);
      out.next_x.block(m, m, m, m).setIdentity();
      out.next_u.topRows(m).diagonal().setConstant(0.5 * h * h);
      out.next_u.middleRows(m, m).diagonal().setConstant(h);
    } else {
      out.next.head(m) = x.head(m) + h * u;
      out.next_u.topRows(m).diagonal().setConstant(h);
    }
    const auto v = accelerating ? x.segment(m, m) : x.segment(0, 0);
    for (std::size_t i = 0; i < config_.agents.size(); ++i) {
      const int n = config_.agents[i].dof(), o = offsets_[i];
      const AgentFlow& f = flow(data, stage, static_cast<int>(i), x.segment(o, n), v, u, false);
      out.next.segment(o, n) = f.next;
      out.next_x.block(o, o, n, n) = f.next_jac.leftCols(n);
      if (accelerating) out.next_x.block(o, m, n, m) = f.next_jac.middleCols(n, m);
      out.next_u.middleRows(o, n) = f.next_jac.rightCols(m);
      if (!accelerating) {  // the joint rates within the agent's bounds
        out.g.segment(r, n) = f.rate;
        out.g_jac.block(r, o, n, n) = f.rate_jac.leftCols(n);
        out.g_jac.block(r, nx_, n, m) = f.rate_jac.rightCols(m);
        r += n;
      } else if (!config_.torque_rows.empty()) {  // the torques of the agent's law on q_i, q_i' = J_i^+ v_o, within its limits
        MatrixXd d_q(n, n), d_qd(n, n), d_u(n, m);
        config_.torque_rows[i].evaluate(x.segment(o, n), f.rate, u, out.g.segment(r, n), d_q, d_qd, d_u);
        out.g_jac.block(r, o, n, n) = d_q + d_qd * f.rate_jac.leftCols(n);
        out.g_jac.block(r, m, n, m) = d_qd * f.rate_jac.middleCols(n, m);
        out.g_jac.block(r, nx_, n, m) = d_u + d_qd * f.rate_jac.rightCols(m);
        r += n;
      }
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
  const bool accelerating = config_.order == 2;
  hess.setZero();
  if (terminal && config_.terminal_weight.size() > 0) hess.topLeftCorner(nx_, nx_) = (2.0 * sigma) * config_.terminal_weight;
  else hess.topLeftCorner(nx_, nx_).diagonal() = 2.0 * sigma * (terminal ? config_.P : config_.Q);
  int r = 0;
  if (!terminal) {
    hess.bottomRightCorner(m, m).diagonal() = 2.0 * sigma * config_.R;
    const auto v = accelerating ? x.segment(m, m) : x.segment(0, 0);
    for (std::size_t i = 0; i < config_.agents.size(); ++i) {
      const int n = config_.agents[i].dof(), o = offsets_[i];
      const int rate_rows = accelerating ? 0 : n;
      // the flow's second derivatives only where a multiplier weighs them (a Gauss-Newton call passes none)
      const bool weighted = !lambda.segment(o, n).isZero(0.0) || !mu.segment(r, rate_rows).isZero(0.0);
      if (weighted) {
        const AgentFlow& f = flow(data, stage, static_cast<int>(i), x.segment(o, n), v, u, true);
        const int inputs = n + config_.order * m;  // the flow's [q_i; (v_o;) u]
        FlowMatrix local = FlowMatrix::Zero(inputs, inputs);
        for (int c = 0; c < n; ++c) {
          local += lambda(o + c) * f.next_hess[c];
          if (rate_rows > 0) local += mu(r + c) * f.rate_hess[c];
        }
        // scatter: the flow's input k is x's index at[k] (u after x)
        std::array<int, kMaxDof + 2 * model::kPoseDim> at{};
        for (int k = 0; k < n; ++k) at[k] = o + k;
        for (int k = 0; k < m; ++k) {
          if (accelerating) at[n + k] = m + k;
          at[inputs - m + k] = nx_ + k;
        }
        for (int a = 0; a < inputs; ++a)
          for (int b = 0; b < inputs; ++b) hess(at[a], at[b]) += local(a, b);
      }
      r += rate_rows;
    }
  }
  r = input_rows(stage);  // the torque rows' curvature is left out (torque_rows.hpp)
  if (stage == 0) return;
  constraints_->add_hessian(stage, x, mu.segment(r, constraints_->rows()), hess.topLeftCorner(nx_, nx_));
}

}  // namespace coop::control
