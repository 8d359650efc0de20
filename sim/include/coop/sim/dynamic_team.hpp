#pragma once
// The dynamic team as a simulation runs it (docs/dynamics.md 2.3): the plant and every robot's inner loop,
// driven by the NMPC's inputs held over each sampling period.
//  - The inner loop of robot i is its torque law (model/torque_law.hpp) with the controller's parameter set
//    (the true masses and inertias times controller.model_scale), on its own q_i, q_i' only; evaluated
//    continuously inside the plant (controller.inner_loop: continuous), at a fixed rate with the torques
//    zero-order held (a digital loop), or once per sample and held (hold).
//  - simulation.plant: full integrates the closed chain (DynamicPlant: CVODE BDF with projection) with the
//    true parameters; linearized integrates the controllers' own prediction model instead (every agent a
//    double integrator for DNMPC; x_o'' = u with q_i' = J_i^+ (v_o + t u) for CNMPC), which is the closed loop
//    the thesis simulated. Either way the torques the laws ask are computed and logged.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "coop/model/torque_law.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/sim/dynamic_plant.hpp"
#include "coop/sim/measurement_noise.hpp"

namespace coop::sim {

class DynamicTeam {
 public:
  /// Throws coop::Error for a kinematic scenario.
  explicit DynamicTeam(const scenario::Scenario& scenario);
  ~DynamicTeam();

  /// Every agent's input held over `duration_s`: its joint accelerations (DNMPC, n_i) or the object's
  /// acceleration (CNMPC, 5). Throws coop::Error for inputs of the wrong size or not finite.
  void advance(const std::vector<Eigen::VectorXd>& inputs, double duration_s);

  const model::TeamState& state() const;
  /// The plant's sample at the present instant (torques: what the laws ask now for `inputs` of the last
  /// advance, zero before the first).
  const PlantSample& sample() const { return sample_; }
  /// q and q' as the sensors see them (q with the scenario's noise).
  std::pair<std::vector<Eigen::VectorXd>, std::vector<Eigen::VectorXd>> measure();
  model::TorqueInput input_kind() const { return input_; }

 private:
  Eigen::VectorXd law_torque(std::size_t agent, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const;
  void advance_linearized(double duration_s);
  void log_linearized_sample();

  scenario::Plant plant_kind_;
  scenario::InnerLoop inner_loop_;
  model::TorqueInput input_;
  double h_;
  std::vector<model::TorqueLaw> laws_;
  model::TeamDynamics truth_;
  std::unique_ptr<DynamicPlant> plant_;  // full
  model::TeamState linearized_;           // linearized
  double t_s_ = 0.0;
  std::vector<Eigen::VectorXd> inputs_;
  PlantSample sample_;
  std::vector<double> shares_;
  MeasurementNoise noise_;
};

}  // namespace coop::sim
