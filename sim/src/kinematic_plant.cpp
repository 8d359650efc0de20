#include "coop/sim/kinematic_plant.hpp"

#include "coop/core/error.hpp"

namespace coop::sim {

KinematicPlant::KinematicPlant(const scenario::Scenario& sc) : noise_(sc.simulation) {
  if (sc.model != scenario::Model::kinematic) throw Error("KinematicPlant: the scenario's model is not kinematic");
  int size = 0;
  for (const auto& a : sc.agents) {
    q_.push_back(a.initial);
    size += a.dof();
  }
  held_rates_.setZero(size);
  integrator_ = std::make_unique<CvodeIntegrator>(
      size, [this](double, const Eigen::VectorXd&, Eigen::VectorXd& ydot) { ydot = held_rates_; });
}

void KinematicPlant::advance(const std::vector<Eigen::VectorXd>& rates, double duration_s) {
  if (rates.size() != q_.size()) throw Error("KinematicPlant: expected " + std::to_string(q_.size()) + " commands");
  for (std::size_t i = 0; i < q_.size(); ++i)
    if (rates[i].size() != q_[i].size() || !rates[i].allFinite())
      throw Error("KinematicPlant: agent " + std::to_string(i) + "'s command must have " + std::to_string(q_[i].size()) +
                  " finite entries");
  Eigen::VectorXd y(held_rates_.size());
  int offset = 0;
  for (std::size_t i = 0; i < q_.size(); ++i) {
    y.segment(offset, q_[i].size()) = q_[i];
    held_rates_.segment(offset, q_[i].size()) = rates[i];
    offset += static_cast<int>(q_[i].size());
  }
  integrator_->integrate(y, t_s_, t_s_ + duration_s);
  t_s_ += duration_s;
  offset = 0;
  for (auto& q : q_) {
    q = y.segment(offset, q.size());
    offset += static_cast<int>(q.size());
  }
}

std::vector<Eigen::VectorXd> KinematicPlant::measure() { return noise_.measure(q_); }

}  // namespace coop::sim
