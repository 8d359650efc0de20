#pragma once
// A DNMPC leader that plans what its followers can follow (docs/ocp.md, "A leader its followers can follow").
//
// The thesis' leader plans the object's motion alone; a follower then has to produce the same object twist
// v = J_1(q_1) q_1' with its own joints, and when that asks more than its rate bounds allow its hard-coupled
// problem is infeasible (a turn about the leader's base swings the object round at the follower's far end).
// The leader's follower-rate rows bound, at every stage k < N, the joint rates each follower j needs for the
// twist the leader plans, J_j^+ v, within a share of j's rate bounds:
//
//   share * rate_min_j <= S(psi_j) B_j T(psi_j)^T J_1(q_1,k) u_k <= share * rate_max_j      (n_j rows per follower)
//
// B_j = J_j^+ at j's start configuration with its base at the origin, heading 0 (the minimum-norm joint rates
// for a twist in j's base frame), T(psi) the rotation of the twist's x, y and S(psi) that of j's base rates
// x', y' into the world; psi_j = psi_1 + (psi_j(0) - psi_1(0)) is j's heading, fixed to the leader's by the
// rigid grasp. The rows are exact in the leader's heading (a turned team needs the same rates in its own
// frame) and take j's arm at its start configuration: the share leaves the rest of j's rates for its arm's
// departures from it and for closing its coupling error. Minimum-norm rates within bounds are sufficient for
// j to follow, not necessary: the rows are conservative.
#include <vector>

#include <Eigen/Core>

#include "coop/model/agent.hpp"

namespace coop::control {

/// What one follower's joints must do to follow an object twist of the leader's.
struct FollowerRates {
  double heading_offset_rad = 0.0;  ///< psi_j - psi_1 (constant under a rigid grasp)
  Eigen::MatrixXd base_frame_rates;  ///< B_j: n_j x 5
  Eigen::VectorXd rate_min, rate_max;  ///< what the leader may ask of j's joint rates: share x its bounds, n_j
};

/// Follower j's rows from the scenario at start-up: the leader's and j's models and start states, j's input
/// bounds (q' within [lo, hi], lo <= 0 <= hi) and the share of them (0 < share <= 1). Throws coop::Error naming
/// the follower's singular arm when J_j has lost rank there.
FollowerRates follower_rates(const model::AgentModel& leader, const Eigen::VectorXd& leader_start, const model::AgentModel& follower,
                             const Eigen::VectorXd& follower_start, const Eigen::VectorXd& input_min, const Eigen::VectorXd& input_max,
                             double share);

/// The rows r(q, u) of every follower (sum n_j, in the followers' order) for the leader's joints q and rates u.
class FollowerRateRows {
 public:
  FollowerRateRows(const model::AgentModel& leader, std::vector<FollowerRates> followers);
  int rows() const { return rows_; }
  const std::vector<FollowerRates>& followers() const { return followers_; }
  /// r(q, u), and its Jacobians dr/dq (rows x n) and dr/du (rows x n).
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd> jacobian_q, Eigen::Ref<Eigen::MatrixXd> jacobian_u) const;
  /// hessian ((2n) square, [q; u]) += sum_r mu_r d2 r_r / d[q; u]2 (exact; the u-u block is zero: r is linear in u).
  void add_hessian(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& u,
                   const Eigen::Ref<const Eigen::VectorXd>& mu, Eigen::Ref<Eigen::MatrixXd> hessian) const;

 private:
  model::AgentModel leader_;
  std::vector<FollowerRates> followers_;
  int rows_ = 0;
};

}  // namespace coop::control
