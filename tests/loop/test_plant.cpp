// The simulator's integrator and the kinematic plant.
#include <gtest/gtest.h>

#include <cmath>

#include "coop/scenario/scenario.hpp"
#include "coop/sim/cvode.hpp"
#include "coop/sim/kinematic_plant.hpp"

using namespace coop;

TEST(Cvode, IntegratesExponentialDecayToTolerance) {
  sim::CvodeIntegrator cvode(2, [](double, const Eigen::VectorXd& y, Eigen::VectorXd& ydot) {
    ydot.resize(2);
    ydot << -y(0), y(1) * std::cos(0.0);
  });
  Eigen::VectorXd y(2);
  y << 1.0, 1.0;
  for (int k = 0; k < 10; ++k) cvode.integrate(y, 0.1 * k, 0.1 * (k + 1));
  EXPECT_NEAR(y(0), std::exp(-1.0), 1e-9);
  EXPECT_NEAR(y(1), std::exp(1.0), 1e-8);
}

TEST(Cvode, NonFiniteRightHandSideIsAnError) {
  sim::CvodeIntegrator cvode(1, [](double, const Eigen::VectorXd&, Eigen::VectorXd& ydot) {
    ydot = Eigen::VectorXd::Constant(1, NAN);
  });
  Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(cvode.integrate(y, 0.0, 0.1), coop::Error);
}

TEST(KinematicPlant, CvodeStepIsTheExactZeroOrderHoldStep) {
  const auto sc = scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  sim::KinematicPlant plant(sc);
  std::vector<Eigen::VectorXd> rates = {Eigen::VectorXd::LinSpaced(6, -0.2, 0.3), Eigen::VectorXd::LinSpaced(6, 0.1, -0.4)};
  std::vector<Eigen::VectorXd> expected = plant.states();
  for (int k = 0; k < 50; ++k) {
    plant.advance(rates, 0.1);
    for (std::size_t i = 0; i < rates.size(); ++i) expected[i] += 0.1 * rates[i];
    rates[0] *= -1.0;  // a jump at every sample
  }
  for (std::size_t i = 0; i < rates.size(); ++i) EXPECT_LT((plant.states()[i] - expected[i]).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(KinematicPlant, NoiseIsOnTheMeasurementOnly) {
  auto sc = scenario::load_scenario(std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml");
  sc.simulation.position_noise_std_m = 0.002;
  sc.simulation.angle_noise_std_rad = 0.005;
  sim::KinematicPlant plant(sc);
  double sum_sq_pos = 0, sum_sq_ang = 0;
  const int samples = 4000;
  for (int k = 0; k < samples; ++k) {
    const auto m = plant.measure();
    sum_sq_pos += std::pow(m[0](0) - sc.agents[0].initial(0), 2);
    sum_sq_ang += std::pow(m[0](4) - sc.agents[0].initial(4), 2);
  }
  EXPECT_NEAR(std::sqrt(sum_sq_pos / samples), 0.002, 0.0002);
  EXPECT_NEAR(std::sqrt(sum_sq_ang / samples), 0.005, 0.0005);
  EXPECT_EQ(plant.states()[0], sc.agents[0].initial);
  EXPECT_THROW(plant.advance({Eigen::VectorXd::Zero(6)}, 0.1), coop::Error);
  EXPECT_THROW(plant.advance({Eigen::VectorXd::Constant(6, NAN), Eigen::VectorXd::Zero(6)}, 0.1), coop::Error);
}
