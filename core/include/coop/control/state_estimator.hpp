#pragma once
// What a controller plans from: its measured state, filtered and brought up to date.
//  - A Kalman filter per measured coordinate (controller.estimator): the process is the controller's own
//    prediction model driven by the inputs it applied, x+ = F(x, u) + w, w ~ N(0, sigma_w^2) per period; the
//    measurement z = x + v, v ~ N(0, sigma_v^2). A coordinate with sigma_v = 0 (the dynamic model's rates,
//    measured exactly) is taken as measured. Scalar per coordinate: F is the identity plus the input's effect
//    in every model's q (F's Jacobian at the goal is I for the kinematic models), so the coordinates' errors
//    are independent to first order.
//  - Delay compensation (controller.measurement_delay, whole periods D): the measurement of period k is the
//    state of period k - D; the filter runs on those, and the estimate is predicted forward over the D
//    inputs applied since (x_k = F(..F(x_{k-D}, u_{k-D})..., u_{k-1})). Before D inputs were applied the
//    missing ones are zero (the robots at rest before the start).
//  - Command latency (the real-time clock, policy::CommandLatency): a command acts `latency_s` after the
//    instant its state describes, the plant meanwhile moved on by the input in force (the last applied). The
//    estimate is moved on over that part of a period, and each past period (the delay's, the filter's) is
//    the input before over its latency, then its own: a part dt of a period on the line from x to F(x, u),
//    exact for the kinematic models' Euler step (the plant holds the joint rates), first order in the latency
//    for the others (the dynamic model's q is off by (h - latency) latency q''/2, 0.05 mm at 2 ms, 1 rad/s^2).
// The inputs are what the controller commanded, told by applied(); the time is the period count (one
// estimate() per period). No DDS, no clock: the caller passes everything in.
#include <deque>
#include <functional>

#include <Eigen/Core>

namespace coop::control {

using Eigen::VectorXd;

struct StateEstimatorConfig {
  /// x+ = F(x, u) over one period: the controller's own prediction model (stage 0's dynamics).
  std::function<VectorXd(const VectorXd& x, const VectorXd& u)> predict;
  int input_dim = 0;
  /// Per coordinate of x: the measurement's standard deviation (0: taken as measured) and the process
  /// noise per period. Empty: no filter (delay compensation alone).
  VectorXd measurement_std, process_std;
  int delay_periods = 0;
  /// The period F spans (s): the command latency's share of it is what the estimate moves on by.
  double sampling_time_s = 0.0;
  /// Rewrites the coordinates derived from others after the filter (the CNMPC's object pose from the agents'
  /// joints); may be empty.
  std::function<void(VectorXd& x)> derive;
};

class StateEstimator {
 public:
  explicit StateEstimator(StateEstimatorConfig config);
  /// The state to plan from this period, from this period's measurement: at the instant its command will act,
  /// `latency_s` (>= 0, less than a period) after the measured one.
  VectorXd estimate(const VectorXd& measured, double latency_s = 0.0);
  /// The input applied over this period (call once per period, after estimate()): from its latency on.
  void applied(const VectorXd& input);
  /// The filter's variance per coordinate (of the delayed state): for tests and reports.
  const VectorXd& variance() const { return variance_; }
  bool filters() const { return config_.measurement_std.size() > 0; }

 private:
  StateEstimatorConfig config_;
  bool started_ = false;
  VectorXd filtered_, variance_;  // of the state delay_periods ago
  struct Applied {
    VectorXd input;
    double latency_s;  // after the period's start it acted
  };
  std::deque<Applied> inputs_;  // the last delay_periods + 2 applied, newest last
  double latency_s_ = 0.0;      // this period's, for the input applied next
  /// x moved on over dt (<= a period) by `input`.
  VectorXd move(const VectorXd& x, const VectorXd& input, double dt) const;
  /// x moved on over the period of inputs_[i] (i >= 1): the one before over its latency, then its own.
  VectorXd period(const VectorXd& x, std::size_t i) const;
};

}  // namespace coop::control
