#pragma once
// What a sensor adds to the agents' states: Gaussian noise of the scenario's position_std on xB, yB and
// angle_std on the angles (the base's yaw and the joints), from the scenario's seed. Never added to the true
// state; rates are measured exactly (motion capture and the servos give poses and angles).
#include <Eigen/Core>
#include <random>
#include <vector>

#include "coop/model/agent.hpp"
#include "coop/scenario/scenario.hpp"

namespace coop::sim {

class MeasurementNoise {
 public:
  explicit MeasurementNoise(const scenario::SimulationSpec& s)
      : position_std_m_(s.position_noise_std_m), angle_std_rad_(s.angle_noise_std_rad), rng_(s.seed) {}
  /// `q` (per agent) as measured.
  std::vector<Eigen::VectorXd> measure(std::vector<Eigen::VectorXd> q) {
    if (position_std_m_ == 0.0 && angle_std_rad_ == 0.0) return q;
    std::normal_distribution<double> position(0.0, position_std_m_), angle(0.0, angle_std_rad_);
    for (auto& x : q)
      for (int j = 0; j < x.size(); ++j)
        x(j) += j < model::kBasePositions ? (position_std_m_ > 0 ? position(rng_) : 0.0) : (angle_std_rad_ > 0 ? angle(rng_) : 0.0);
    return q;
  }

 private:
  double position_std_m_, angle_std_rad_;
  std::mt19937_64 rng_;
};

}  // namespace coop::sim
