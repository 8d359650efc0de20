#include "coop/control/state_estimator.hpp"

#include <string>

#include "coop/core/error.hpp"

namespace coop::control {

StateEstimator::StateEstimator(StateEstimatorConfig config) : config_(std::move(config)) {
  if (!config_.predict) throw Error("StateEstimator: needs the prediction model");
  if (config_.delay_periods < 0) throw Error("StateEstimator: the delay must be >= 0 periods");
  if (config_.measurement_std.size() != config_.process_std.size())
    throw Error("StateEstimator: the measurement and process noise need one entry per coordinate each");
  if ((config_.measurement_std.array() < 0.0).any() || (config_.process_std.array() < 0.0).any() ||
      !config_.measurement_std.allFinite() || !config_.process_std.allFinite())
    throw Error("StateEstimator: noise levels must be finite and >= 0");
  for (int j = 0; j <= config_.delay_periods + 1; ++j) inputs_.push_back({VectorXd::Zero(config_.input_dim), 0.0});
}

VectorXd StateEstimator::move(const VectorXd& x, const VectorXd& input, double dt) const {
  if (dt <= 0.0) return x;
  if (dt >= config_.sampling_time_s) return config_.predict(x, input);  // the whole period (the lock-step clock's)
  return x + (dt / config_.sampling_time_s) * (config_.predict(x, input) - x);
}

VectorXd StateEstimator::period(const VectorXd& x, std::size_t i) const {
  const double latency = inputs_[i].latency_s;
  if (latency <= 0.0) return config_.predict(x, inputs_[i].input);
  return move(move(x, inputs_[i - 1].input, latency), inputs_[i].input, config_.sampling_time_s - latency);
}

VectorXd StateEstimator::estimate(const VectorXd& measured, double latency_s) {
  if (!(latency_s >= 0.0) || (latency_s > 0.0 && !(latency_s < config_.sampling_time_s)))
    throw Error("StateEstimator: the command latency must be >= 0 and less than the sampling time, got " + std::to_string(latency_s) + " s");
  if (filters() && measured.size() != config_.measurement_std.size())
    throw Error("StateEstimator: expected a state of " + std::to_string(config_.measurement_std.size()) + " entries, got " +
                std::to_string(measured.size()));
  if (!filters()) {
    filtered_ = measured;
  } else if (!started_) {
    filtered_ = measured;
    variance_ = config_.measurement_std.array().square();
  } else {
    // predict the delayed state over the period before it (the input applied delay_periods + 1 periods ago) ...
    const VectorXd prior = period(filtered_, 1);
    const VectorXd prior_variance = variance_.array() + config_.process_std.array().square();
    // ... and correct it by the measurement, coordinate by coordinate
    const VectorXd r = config_.measurement_std.array().square();
    for (int i = 0; i < prior.size(); ++i) {
      const double s = prior_variance(i) + r(i);
      const double gain = s > 0.0 ? prior_variance(i) / s : 1.0;
      filtered_(i) = prior(i) + gain * (measured(i) - prior(i));
      variance_(i) = (1.0 - gain) * prior_variance(i);
    }
    if (config_.derive) config_.derive(filtered_);
  }
  started_ = true;
  VectorXd now = filtered_;  // forward over the delay, by the inputs applied since the measured instant
  for (std::size_t i = 2; i < inputs_.size(); ++i) now = period(now, i);
  now = move(now, inputs_.back().input, latency_s);  // to the instant this period's command acts
  latency_s_ = latency_s;
  if (config_.derive && (config_.delay_periods > 0 || latency_s > 0.0)) config_.derive(now);
  return now;
}

void StateEstimator::applied(const VectorXd& input) {
  if (input.size() != config_.input_dim)
    throw Error("StateEstimator: expected an input of " + std::to_string(config_.input_dim) + " entries, got " +
                std::to_string(input.size()));
  inputs_.pop_front();
  inputs_.push_back({input, latency_s_});
}

}  // namespace coop::control
