#pragma once
// The dynamic team as a simulation runs it (docs/dynamics.md): the plant and every robot's inner loop,
// driven by the NMPC's inputs held over each sampling period.
//  - The inner loop of robot i is its torque law (model/torque_law.hpp) with the controller's parameter set
//    (the true masses and inertias times controller.model_scale), on its own q_i, q_i' only, its input
//    corrected by a critically damped PD (controller.tracking_bandwidth w: w^2, 2 w) on the deviation from its
//    reference: the trajectory its inputs predict, integrated from its first measured state (for CNMPC its
//    implied object pose k_i(q_i), and its joints along q' = J^+ v in the self-motion; for DNMPC its q_i), re-seeded
//    from the measurement when more than 0.1 (m, rad) off. For DNMPC only the leader (priority 1) applies the PD
//    in every direction; a follower applies it in its self-motion only and is compliant in the object's
//    directions (its input fed forward): two agents each holding their own integrated reference there
//    disagree and fight through the grasp, and one reset every period lets gravity's error sag the object.
//    Zero when the plant follows the prediction, the cure when the masses are off; evaluated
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
  /// The input that stops robot `agent` within a period from the true state, within its input bounds: its
  /// q'' = -q'/h (DNMPC), or x_o'' = -x_o'/h (CNMPC): what a robot without a command (or with a STOP that
  /// carries none) gets.
  Eigen::VectorXd braking_input(std::size_t agent) const;

 private:
  Eigen::VectorXd law_torque(std::size_t agent, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const;
  void start_period(double duration_s);  // the references brought to the period's start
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
  double bandwidth_;
  double period_start_s_ = 0.0;
  // per agent at the period's start: q_i, q_i' (DNMPC) or k_i, J_i q_i' and the joints (CNMPC)
  std::vector<Eigen::VectorXd> reference_position_, reference_rate_, reference_joints_;
  std::vector<Eigen::VectorXd> previous_inputs_;
  double previous_duration_s_ = 0.0;
  PlantSample sample_;
  std::vector<double> shares_;
  std::vector<bool> leads_;  // DNMPC: the leader (priority 1) holds its own reference in every direction
  std::vector<Eigen::VectorXd> input_min_, input_max_;  // per agent: the bounds of its input
  MeasurementNoise noise_;
};

}  // namespace coop::sim
