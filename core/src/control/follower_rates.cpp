#include "coop/control/follower_rates.hpp"

#include <array>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

#include "coop/core/error.hpp"
#include "coop/core/limits.hpp"
#include "coop/model/dual2.hpp"

namespace coop::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;

FollowerRates follower_rates(const model::AgentModel& leader, const VectorXd& leader_start, const model::AgentModel& follower,
                             const VectorXd& follower_start, const VectorXd& input_min, const VectorXd& input_max, double share) {
  leader.check_state(leader_start);
  follower.check_state(follower_start);
  const int n = follower.dof();
  if (input_min.size() != n || input_max.size() != n)
    throw Error("follower rates: the follower's input bounds need " + std::to_string(n) + " entries");
  if (!(share > 0.0 && share <= 1.0)) throw Error("follower rates: the share of the follower's rates must be in (0, 1]");
  for (int c = 0; c < n; ++c)
    if (!(input_min(c) <= 0.0 && input_max(c) >= 0.0))
      throw Error("follower rates: the follower's input bounds must hold 0 (joint " + std::to_string(c) + ")");
  FollowerRates f;
  f.heading_offset_rad = follower_start(2) - leader_start(2);
  VectorXd at_origin = follower_start;
  at_origin.head(model::kBaseDof).setZero();
  MatrixXd jacobian(model::kPoseDim, n);
  follower.object_pose_jacobian(at_origin, jacobian);
  try {
    f.base_frame_rates = model::weighted_pseudo_inverse(jacobian, MatrixXd::Identity(n, n));
  } catch (const Error& e) {
    throw Error(std::string("follower rates: the follower's arm is singular at its start: ") + e.what());
  }
  // an infinite bound asks nothing of the leader: it stays infinite
  f.rate_min = share * input_min;
  f.rate_max = share * input_max;
  return f;
}

namespace {

// v = J_1(q) u, the object twist the leader's rates give, for any scalar type D.
template <class D>
std::array<D, model::kPoseDim> object_twist(const model::AgentModel& leader, const D* q, const D* u) {
  constexpr int m = model::kPoseDim;
  const int n = leader.dof();
  std::array<D, m * limits::kMaxJoints> jac;
  leader.object_pose_jacobian_generic(q, jac.data());
  std::array<D, m> v;
  for (int c = 0; c < m; ++c) {
    D acc = jac[c] * u[0];
    for (int k = 1; k < n; ++k) acc += jac[k * m + c] * u[k];
    v[c] = acc;
  }
  return v;
}

// T(psi)' v: the twist in a base frame of heading psi (c = cos psi, s = sin psi).
template <class D>
std::array<D, model::kPoseDim> in_base_frame(const D& c, const D& s, const std::array<D, model::kPoseDim>& v) {
  return {c * v[0] + s * v[1], c * v[1] - s * v[0], v[2], v[3], v[4]};
}

// Calls visit(f, row, c, s, body) for each follower f, its first row, c and s of its heading and the leader's
// twist v = J_1(q) u in its base frame (T(psi_j)' v), for any scalar type D.
template <class D, class Visit>
void visit_followers(const model::AgentModel& leader, const std::vector<FollowerRates>& followers, const D* q, const D* u, Visit&& visit) {
  const std::array<D, model::kPoseDim> v = object_twist(leader, q, u);
  int row = 0;
  for (const FollowerRates& f : followers) {
    using std::cos;
    using std::sin;
    const D psi = q[2] + f.heading_offset_rad;
    const D c = cos(psi), s = sin(psi);
    visit(f, row, c, s, in_base_frame(c, s, v));
    row += static_cast<int>(f.base_frame_rates.rows());
  }
}

// The rows of every follower at the leader's q, u for any scalar type D (double, Dual1T, Dual2T): each
// follower's rates S(psi_j) B_j T(psi_j)' v, handed row by row to `emit(row, value)`.
template <class D, class Emit>
void rows_generic(const model::AgentModel& leader, const std::vector<FollowerRates>& followers, const D* q, const D* u, Emit&& emit) {
  visit_followers(leader, followers, q, u, [&](const FollowerRates& f, int row, const D& c, const D& s, const auto& body) {
    std::array<D, limits::kMaxJoints> rates;
    const int nj = static_cast<int>(f.base_frame_rates.rows());
    for (int r = 0; r < nj; ++r) {
      D acc = body[0] * f.base_frame_rates(r, 0);
      for (int k = 1; k < model::kPoseDim; ++k) acc += body[k] * f.base_frame_rates(r, k);
      rates[r] = acc;
    }
    emit(row, c * rates[0] - s * rates[1]);
    emit(row + 1, s * rates[0] + c * rates[1]);
    for (int r = 2; r < nj; ++r) emit(row + r, rates[r]);
  });
}

// mu' r(q, u), the rows weighted, for any scalar type D: (S' mu_j)' B_j (T' v) per follower, so that the
// Hessian is one scalar's (contracted before the AD, not one AD result per row).
template <class D>
D weighted_rows_generic(const model::AgentModel& leader, const std::vector<FollowerRates>& followers, const D* q, const D* u,
                        const Eigen::Ref<const VectorXd>& mu) {
  D total = model::zero_like(q[0]);
  visit_followers(leader, followers, q, u, [&](const FollowerRates& f, int row, const D& c, const D& s, const auto& body) {
    const D a0 = c * mu(row) + s * mu(row + 1), a1 = c * mu(row + 1) - s * mu(row);
    const int nj = static_cast<int>(f.base_frame_rates.rows());
    for (int k = 0; k < model::kPoseDim; ++k) {
      double rest = 0.0;
      for (int r = 2; r < nj; ++r) rest += f.base_frame_rates(r, k) * mu(row + r);
      total += (a0 * f.base_frame_rates(0, k) + a1 * f.base_frame_rates(1, k) + rest) * body[k];
    }
  });
  return total;
}

// AD over the inputs rows depend on, [psi, a_1..a_m, u_1..u_n] (N = 2n - 2; xB, yB enter no J): local index
// -> index in [q; u].
int global_index(int local, int links) {
  const int n = model::kBaseDof + links;
  return local <= links ? local + model::kBasePositions : n + (local - links - 1);
}

// body(q, u) on the leader's q and u as duals (second-order with kHessian, else first-order) over N inputs
template <int N, bool kHessian, class Body>
void with_duals(const model::AgentModel& leader, const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& u, Body&& body) {
  using D = std::conditional_t<kHessian, model::Dual2T<N>, model::Dual1T<N>>;
  const int links = leader.links(), n = leader.dof();
  std::array<D, limits::kMaxJoints> qd, ud;
  for (int i = 0; i < model::kBasePositions; ++i) qd[i] = D(q(i), N);
  for (int i = model::kBasePositions; i < n; ++i) qd[i] = D::variable(q(i), i - model::kBasePositions, N);
  for (int i = 0; i < n; ++i) ud[i] = D::variable(u(i), links + 1 + i, N);
  body(qd.data(), ud.data());
}

template <bool kHessian, class Body, int... kLinks>
void dispatch(const model::AgentModel& leader, const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& u, Body&& body,
              std::integer_sequence<int, kLinks...>) {
  const int links = leader.links();
  const bool found = ((links == kLinks + 1 ? (with_duals<2 * (kLinks + 1) + 4, kHessian>(leader, q, u, body), true) : false) || ...);
  if (!found) throw Error("follower rates: a leader with " + std::to_string(links) + " arm links");
}

}  // namespace

FollowerRateRows::FollowerRateRows(const model::AgentModel& leader, std::vector<FollowerRates> followers)
    : leader_(leader), followers_(std::move(followers)) {
  if (leader.links() > limits::kMaxLinksDnmpc)
    throw Error("follower rates: a leader arm of at most " + std::to_string(limits::kMaxLinksDnmpc) + " links");
  for (const auto& f : followers_) {
    const auto nj = f.base_frame_rates.rows();
    if (f.base_frame_rates.cols() != model::kPoseDim || nj < model::kBaseDof || nj > limits::kMaxJoints || f.rate_min.size() != nj ||
        f.rate_max.size() != nj)
      throw Error("follower rates: a follower's rates need B of n_j x 5 (3 <= n_j <= " + std::to_string(limits::kMaxJoints) +
                  ") and n_j bounds");
    rows_ += static_cast<int>(nj);
  }
}

void FollowerRateRows::evaluate(const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& u, Eigen::Ref<VectorXd> r,
                                Eigen::Ref<MatrixXd> jacobian_q, Eigen::Ref<MatrixXd> jacobian_u) const {
  const int links = leader_.links();
  jacobian_q.setZero();
  jacobian_u.setZero();
  auto out = [&](int row, const auto& d) {
    r(row) = d.value();
    const auto& g = d.gradient();
    for (int i = 0; i < g.size(); ++i) {
      const int k = global_index(i, links);
      if (k < leader_.dof()) jacobian_q(row, k) = g(i);
      else jacobian_u(row, k - leader_.dof()) = g(i);
    }
  };
  dispatch<false>(leader_, q, u, [&](const auto* qd, const auto* ud) { rows_generic(leader_, followers_, qd, ud, out); },
                  std::make_integer_sequence<int, limits::kMaxLinksDnmpc>{});
}

void FollowerRateRows::add_hessian(const Eigen::Ref<const VectorXd>& q, const Eigen::Ref<const VectorXd>& u,
                                   const Eigen::Ref<const VectorXd>& mu, Eigen::Ref<MatrixXd> hessian) const {
  if (mu.isZero(0.0)) return;
  const int links = leader_.links();
  auto body = [&](const auto* qd, const auto* ud) {
    const auto h = weighted_rows_generic(leader_, followers_, qd, ud, mu).hessian();
    for (int i = 0; i < h.rows(); ++i)
      for (int j = 0; j < h.cols(); ++j) hessian(global_index(i, links), global_index(j, links)) += h(i, j);
  };
  dispatch<true>(leader_, q, u, body, std::make_integer_sequence<int, limits::kMaxLinksDnmpc>{});
}

}  // namespace coop::control
