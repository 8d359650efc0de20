#pragma once
// The kinematic team plant: every agent integrates its own joint-rate command, q_i' = u_i, held constant over
// the sampling period (zero-order hold), with CVODE between samples (for q' = u its result is h u to
// round-off, test KinematicPlant.CvodeStepIsTheExactZeroOrderHoldStep), so the agents' implied object poses
// may drift apart (the grasp error). Measurement noise is added to what is published, never to the
// true state.
#include <Eigen/Core>
#include <memory>
#include <random>
#include <vector>

#include "coop/scenario/scenario.hpp"
#include "coop/sim/cvode.hpp"
#include "coop/sim/measurement_noise.hpp"

namespace coop::sim {

class KinematicPlant {
 public:
  explicit KinematicPlant(const scenario::Scenario& scenario);
  const std::vector<Eigen::VectorXd>& states() const { return q_; }
  /// Applies `rates` (one per agent, n_i each, finite) over `duration_s`. Throws coop::Error otherwise.
  void advance(const std::vector<Eigen::VectorXd>& rates, double duration_s);
  /// The states as a sensor sees them (MeasurementNoise).
  std::vector<Eigen::VectorXd> measure();

 private:
  std::vector<Eigen::VectorXd> q_;
  std::unique_ptr<CvodeIntegrator> integrator_;
  Eigen::VectorXd held_rates_;  // the zero-order-held input of the current period, all agents stacked
  double t_s_ = 0.0;
  MeasurementNoise noise_;
};

}  // namespace coop::sim
