#pragma once
// The dynamic team plant: the full closed chain (every agent's base and arm, the object, the rigid grasps) in
// maximal coordinates (docs/dynamics.md, "The plants"). State y = [q_1..q_N, x_o, q_1'..q_N', x_o', W]
// (W: the work the torques and the damping did, for the work-energy check); the right-hand side is the
// closed form of TeamDynamics with the torques of each agent's inner loop evaluated inside it (continuous
// state feedback on the agent's own q_i, q_i'), saturated to the agent's torque limits. Integrated by CVODE
// BDF with a projection after every step onto the grasp constraints (positions by Gauss-Newton in the
// kinetic-energy metric, then velocities), stopped and re-initialized at every sample.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "coop/model/dynamics.hpp"
#include "coop/sim/cvode.hpp"

namespace coop::sim {

struct DynamicPlantOptions {
  bool projection = true;
  double relative_tolerance = 1e-8, absolute_tolerance = 1e-10;
  /// Per agent (n_i each) or empty: no limit. The inner loop's torque is clamped to them.
  std::vector<Eigen::VectorXd> torque_min, torque_max;
  std::vector<double> load_shares;  ///< for the internal-wrench metric only (the motion does not depend on them); empty: 1/N
};

/// What the plant logs at every sample.
struct PlantSample {
  double time_s = 0.0;
  double energy_j = 0.0;               ///< kinetic + potential, agents and object
  double work_j = 0.0;                 ///< int (tau^T q' - q'^T D q') dt since the start
  double position_residual = 0.0;      ///< max |k_i(q_i) - x_o| (m, rad)
  double velocity_residual = 0.0;      ///< max |J_i q_i' - x_o'|
  double max_internal_force = 0.0;     ///< max_i |F_i - c_i (M_o x_o'' + h_o)|
  std::vector<Eigen::VectorXd> torque;  ///< applied (after saturation), at the sample
  int saturated_agents = 0;            ///< agents whose torque hit a limit at the sample
};

class DynamicPlant {
 public:
  /// One agent's inner loop: (agent index, time, q_i, q_i') -> tau_i (n_i). Called inside the right-hand side.
  using TorqueSource = std::function<Eigen::VectorXd(std::size_t agent, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd)>;

  /// `initial` is made consistent first (projected onto the grasp constraints). Throws coop::Error for a
  /// state that does not fit the team or torque limits of the wrong size.
  DynamicPlant(model::TeamDynamics truth, const model::TeamState& initial, DynamicPlantOptions options = {});
  ~DynamicPlant();

  const model::TeamDynamics& truth() const { return truth_; }
  const model::TeamState& state() const { return state_; }
  double time_s() const { return t_s_; }

  /// Integrates over `duration_s` with the torques of `source`, then logs a sample. Throws coop::Error when
  /// CVODE fails (its flag) or a torque is not finite.
  const PlantSample& advance(double duration_s, const TorqueSource& source);
  const PlantSample& last_sample() const { return sample_; }

  /// The projection of a state onto the grasp constraints (positions, then velocities); exposed for tests.
  void project(model::TeamState& state) const;
  /// The residuals max |k_i - x_o| and max |J_i q_i' - x_o'| of a state.
  std::pair<double, double> residuals(const model::TeamState& state) const;

  long integrator_steps() const;

 private:
  struct GraspMetric;
  GraspMetric project_state(model::TeamState& state) const;  // project(), returning the metric at the result
  void unpack(const Eigen::VectorXd& y, model::TeamState& s) const;
  void pack(const model::TeamState& s, double work, Eigen::VectorXd& y) const;
  void rhs(double t, const Eigen::VectorXd& y, Eigen::VectorXd& ydot);
  void projection(const Eigen::VectorXd& y, Eigen::VectorXd& correction, Eigen::Ref<Eigen::VectorXd> error);
  Eigen::VectorXd saturate(std::size_t agent, const Eigen::VectorXd& tau, bool* hit) const;
  void log_sample();

  model::TeamDynamics truth_;
  DynamicPlantOptions options_;
  std::vector<int> offset_;  // each agent's first coordinate in the stacked q
  int n_total_ = 0;
  model::TeamState state_;
  double work_j_ = 0.0;
  double t_s_ = 0.0;
  const TorqueSource* source_ = nullptr;
  std::unique_ptr<CvodeIntegrator> integrator_;
  PlantSample sample_;
  // scratch for the right-hand side
  model::TeamState scratch_;
  std::vector<model::AgentTerms> terms_;
  std::vector<Eigen::VectorXd> torque_;
  model::TeamAccelerations acc_;
};

}  // namespace coop::sim
