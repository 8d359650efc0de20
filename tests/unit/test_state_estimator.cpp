// control::StateEstimator: the Kalman filter on a controller's measured state and the delay compensation,
// against their known numbers (the steady-state gain of a random walk, exact prediction with exact inputs).
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <random>

#include "coop/control/state_estimator.hpp"
#include "coop/core/error.hpp"

using namespace coop;
using Eigen::VectorXd;

namespace {

constexpr double kPeriod = 0.1;

// the kinematic DNMPC's model: q+ = q + h u
control::StateEstimatorConfig integrator(int n, double measurement_std, double process_std, int delay) {
  control::StateEstimatorConfig c;
  c.predict = [](const VectorXd& x, const VectorXd& u) { return VectorXd(x + kPeriod * u); };
  c.input_dim = n;
  if (measurement_std >= 0) {
    c.measurement_std = VectorXd::Constant(n, measurement_std);
    c.process_std = VectorXd::Constant(n, process_std);
  }
  c.delay_periods = delay;
  return c;
}

VectorXd input_at(int k) { return (VectorXd(2) << 0.2 * std::sin(0.3 * k), -0.1 + 0.01 * k).finished(); }

}  // namespace

TEST(StateEstimator, TheGainSettlesAtTheRandomWalksSteadyStateKalmanGain) {
  // p- = p + q, p = p- r / (p- + r): p-_inf = (q + sqrt(q^2 + 4 q r)) / 2, gain p-_inf / (p-_inf + r)
  const double sv = 0.002, sw = 0.0005, q = sw * sw, r = sv * sv;
  control::StateEstimator est(integrator(2, sv, sw, 0));
  for (int k = 0; k < 200; ++k) {
    est.estimate(VectorXd::Zero(2));
    est.applied(VectorXd::Zero(2));
  }
  const double prior = (q + std::sqrt(q * q + 4 * q * r)) / 2;
  const double gain = prior / (prior + r);
  EXPECT_NEAR(est.variance()(0), (1 - gain) * prior, 1e-12 * r);
  EXPECT_NEAR(gain, 0.2207, 1e-4);  // sigma_w / sigma_v = 1/4
}

TEST(StateEstimator, WithExactMeasurementsAndInputsTheEstimateIsTheTruth) {
  control::StateEstimator est(integrator(2, 0.002, 0.0005, 0));
  VectorXd x = (VectorXd(2) << 0.3, -0.1).finished();
  for (int k = 0; k < 50; ++k) {
    EXPECT_LT((est.estimate(x) - x).cwiseAbs().maxCoeff(), 1e-15) << k;
    est.applied(input_at(k));
    x += kPeriod * input_at(k);
  }
}

TEST(StateEstimator, ADelayOfWholePeriodsIsPredictedAwayByTheInputsApplied) {
  for (int delay : {1, 2, 3}) {
    SCOPED_TRACE(delay);
    for (bool filter : {false, true}) {
      control::StateEstimator est(integrator(2, filter ? 0.002 : -1.0, 0.0005, delay));
      VectorXd x = (VectorXd(2) << 0.3, -0.1).finished();
      std::deque<VectorXd> line;  // the measurement of period k is the state of k - delay (the first before that)
      for (int k = 0; k < 40; ++k) {
        line.push_back(x);
        if (static_cast<int>(line.size()) > delay + 1) line.pop_front();
        EXPECT_LT((est.estimate(line.front()) - x).cwiseAbs().maxCoeff(), 1e-14) << "period " << k;
        est.applied(input_at(k));
        x += kPeriod * input_at(k);
      }
    }
  }
}

TEST(StateEstimator, TheCommandLatencyIsPredictedAwayByTheInputInForce) {
  // the real-time clock's hold: the command of period k acts from t_k + latency_k until the next one acts, so
  // at t_k + latency_k the plant is x(t_k) + latency_k u_{k-1}: the estimate is that state, with a whole period
  // of measurement delay too
  for (int delay : {0, 1}) {
    SCOPED_TRACE(delay);
    auto c = integrator(2, -1.0, 0.0, delay);
    c.sampling_time_s = kPeriod;
    control::StateEstimator est(c);
    VectorXd x = (VectorXd(2) << 0.3, -0.1).finished();  // at t_k
    VectorXd in_force = VectorXd::Zero(2);
    std::deque<VectorXd> line;
    for (int k = 0; k < 40; ++k) {
      const double latency = 0.001 + 0.0005 * (k % 7);  // 1 to 4 ms, varying
      line.push_back(x);
      if (static_cast<int>(line.size()) > delay + 1) line.pop_front();
      const VectorXd acts_on = x + latency * in_force;  // the state when this period's command acts
      EXPECT_LT((est.estimate(line.front(), latency) - acts_on).cwiseAbs().maxCoeff(), 1e-14) << "period " << k;
      est.applied(input_at(k));
      x = acts_on + (kPeriod - latency) * input_at(k);  // to t_{k+1}: this command until then ...
      in_force = input_at(k);                           // ... and into the next period until its command acts
    }
  }
  control::StateEstimator est(integrator(2, -1.0, 0.0, 0));  // no sampling time: no latency to move by
  EXPECT_THROW(est.estimate(VectorXd::Zero(2), 0.001), coop::Error);
  auto c = integrator(2, -1.0, 0.0, 0);
  c.sampling_time_s = kPeriod;
  control::StateEstimator bounded(c);
  EXPECT_THROW(bounded.estimate(VectorXd::Zero(2), kPeriod), coop::Error);  // a whole period is a delay, not a latency
  EXPECT_THROW(bounded.estimate(VectorXd::Zero(2), -0.001), coop::Error);
}

TEST(StateEstimator, NoisyMeasurementsAreFilteredToTheSteadyStateErrorOfTheGain) {
  // sigma_v = 2 mm; the filter assumes sigma_w = 0.5 mm per period, the true motion is the prediction's. With
  // the steady gain K the error e+ = (1 - K) e - K v has the variance K r / (2 - K): 0.70 mm against the raw 2 mm
  const double sv = 0.002;
  control::StateEstimator est(integrator(2, sv, 0.0005, 0));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, sv);
  VectorXd x = VectorXd::Zero(2);
  double raw = 0.0, filtered = 0.0;
  int count = 0;
  for (int k = 0; k < 2000; ++k) {
    const VectorXd z = x + VectorXd::NullaryExpr(2, [&](Eigen::Index) { return noise(rng); });
    const VectorXd e = est.estimate(z);
    if (k >= 50) {
      raw += (z - x).squaredNorm();
      filtered += (e - x).squaredNorm();
      count += 2;
    }
    est.applied(input_at(k));
    x += kPeriod * input_at(k);
  }
  const double raw_rms = std::sqrt(raw / count), filtered_rms = std::sqrt(filtered / count);
  EXPECT_NEAR(raw_rms, sv, 0.1 * sv);
  EXPECT_LT(filtered_rms, raw_rms / 2);
  const double q = 0.0005 * 0.0005, r = sv * sv, prior = (q + std::sqrt(q * q + 4 * q * r)) / 2, gain = prior / (prior + r);
  EXPECT_NEAR(filtered_rms, std::sqrt(gain * r / (2 - gain)), 0.05 * filtered_rms);
}

TEST(StateEstimator, ACoordinateMeasuredExactlyIsTakenAsMeasured) {
  auto c = integrator(2, 0.002, 0.0005, 0);
  c.measurement_std(1) = 0.0;
  control::StateEstimator est(c);
  est.estimate(VectorXd::Zero(2));
  est.applied(VectorXd::Zero(2));
  const VectorXd e = est.estimate((VectorXd(2) << 0.01, 0.01).finished());
  const double r = 0.002 * 0.002, q = 0.0005 * 0.0005;
  EXPECT_NEAR(e(0), 0.01 * (r + q) / (2 * r + q), 1e-15);  // filtered: the second sample's gain, the first's variance r
  EXPECT_EQ(e(1), 0.01);   // exact
}

TEST(StateEstimator, BadSizesAndNoiseLevelsAreNamedErrors) {
  auto c = integrator(2, 0.002, 0.0005, 0);
  c.process_std = VectorXd::Constant(3, 0.001);
  EXPECT_THROW(control::StateEstimator{c}, coop::Error);
  c = integrator(2, 0.002, 0.0005, 0);
  c.measurement_std(0) = -1.0;
  EXPECT_THROW(control::StateEstimator{c}, coop::Error);
  control::StateEstimator est(integrator(2, 0.002, 0.0005, 0));
  EXPECT_THROW(est.estimate(VectorXd::Zero(3)), coop::Error);
  EXPECT_THROW(est.applied(VectorXd::Zero(1)), coop::Error);
  c = integrator(2, 0.002, 0.0005, -1);
  EXPECT_THROW(control::StateEstimator{c}, coop::Error);
}
