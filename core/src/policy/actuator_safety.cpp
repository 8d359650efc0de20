#include "coop/policy/actuator_safety.hpp"

#include <cmath>

#include "coop/core/error.hpp"

namespace coop::policy {

namespace {
const CommandHold::Advance kNoPlant = [](const std::vector<Eigen::VectorXd>&, double) {};
}

ActuatorSafety::ActuatorSafety(ActuatorLimits limits)
    : limits_(std::move(limits)), hold_({static_cast<int>(limits_.rate_max.size())}, std::max(2, limits_.watchdog_periods)) {
  const auto n = limits_.rate_max.size();
  if (n == 0 || limits_.accel_max.size() != n || limits_.q_min.size() != n || limits_.q_max.size() != n)
    throw Error("ActuatorSafety: rate_max, accel_max, q_min and q_max need one entry per joint");
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!(limits_.rate_max(j) > 0) || !std::isfinite(limits_.rate_max(j)))
      throw Error("ActuatorSafety: rate_max[" + std::to_string(j) + "] must be finite and > 0");
    if (!(limits_.accel_max(j) > 0) || !std::isfinite(limits_.accel_max(j)))
      throw Error("ActuatorSafety: accel_max[" + std::to_string(j) + "] must be finite and > 0");
    if (!(limits_.q_min(j) < limits_.q_max(j))) throw Error("ActuatorSafety: q_min[" + std::to_string(j) + "] >= q_max");
  }
  if (limits_.watchdog_periods < 2) throw Error("ActuatorSafety: the watchdog needs at least 2 periods");
  output_ = Eigen::VectorXd::Zero(n);
  hold_.on_expired = [this](std::size_t, double) { go_stale("the command expired before the next one came"); };
}

void ActuatorSafety::go_stale(const std::string& why) {
  if (state_ != State::driving) return;
  state_ = State::stale;
  reason_ = why;
  ++counters_.stale;
}

std::string ActuatorSafety::command(double t, std::uint32_t cycle, const Eigen::VectorXd& rates, double expiry_s) {
  auto reject = [&](const std::string& why) {
    ++counters_.rejected;
    return why;
  };
  if (state_ == State::estop) return reject("the e-stop is latched (" + reason_ + ")");
  if (rates.size() != limits_.rate_max.size())
    return reject("the command has " + std::to_string(rates.size()) + " values, the robot " +
                  std::to_string(limits_.rate_max.size()) + " joints");
  if (!rates.allFinite()) return reject("the command holds a value that is not finite");
  if (!std::isfinite(expiry_s) || expiry_s < 0) return reject("the command's expiry is not a finite time >= 0");
  if (have_cycle_ && cycle <= last_cycle_)
    return reject("cycle " + std::to_string(cycle) + " is not newer than the last taken, " + std::to_string(last_cycle_));
  Eigen::VectorXd clamped = rates.cwiseMax(-limits_.rate_max).cwiseMin(limits_.rate_max);
  if (clamped != rates) ++counters_.clamped;
  if (!started_) {
    hold_.start(t);
    output_t_ = t;
    started_ = true;
  }
  hold_.accept(0, clamped, cycle, std::max(t, hold_.now()), expiry_s, kNoPlant);
  have_cycle_ = true;
  last_cycle_ = cycle;
  state_ = State::driving;
  reason_.clear();
  ++counters_.taken;
  return {};
}

void ActuatorSafety::controller_stop(double t, std::uint32_t cycle) {
  if (started_) hold_.advance_to(std::max(t, hold_.now()), kNoPlant);
  if (!have_cycle_ || cycle > last_cycle_) {
    have_cycle_ = true;
    last_cycle_ = cycle;
  }
  if (state_ == State::driving || state_ == State::waiting) {
    state_ = State::stale;
    reason_ = "the controller sent a stop";
    ++counters_.stale;
  }
}

void ActuatorSafety::latch(double t, const std::string& reason) {
  if (state_ == State::estop) return;
  if (started_) hold_.advance_to(std::max(t, hold_.now()), kNoPlant);
  state_ = State::estop;
  reason_ = reason;
}

void ActuatorSafety::rearm(double t) {
  if (state_ != State::estop) return;
  hold_ = CommandHold({static_cast<int>(limits_.rate_max.size())}, limits_.watchdog_periods);
  hold_.on_expired = [this](std::size_t, double) { go_stale("the command expired before the next one came"); };
  hold_.start(t);
  started_ = true;
  state_ = State::waiting;  // rule 1: a fresh command (a newer cycle than any taken) is needed
  reason_.clear();
}

void ActuatorSafety::end_of_period(std::uint32_t cycle) {
  if (state_ != State::driving) return;
  if (!hold_.watchdog(cycle, std::nullopt).empty())
    go_stale("no new command for " + std::to_string(limits_.watchdog_periods) + " periods");
}

Eigen::VectorXd ActuatorSafety::output(double t, const Eigen::VectorXd& q) {
  if (!started_) {
    output_t_ = t;
    return output_;  // zero: nothing was ever commanded
  }
  if (t > hold_.now()) hold_.advance_to(t, kNoPlant);
  Eigen::VectorXd target = Eigen::VectorXd::Zero(output_.size());
  if (state_ == State::driving) target = hold_.rates()[0];
  for (Eigen::Index j = 0; j < target.size() && j < q.size(); ++j)  // rule 4: not further out of a limit
    if ((q(j) >= limits_.q_max(j) && target(j) > 0) || (q(j) <= limits_.q_min(j) && target(j) < 0)) target(j) = 0;
  const double dt = std::max(0.0, t - output_t_);
  output_t_ = std::max(output_t_, t);
  const Eigen::VectorXd step = limits_.accel_max * dt;
  for (Eigen::Index j = 0; j < output_.size(); ++j) {  // within a rounding of the step: there (a stop ends at 0)
    const double gap = target(j) - output_(j);
    output_(j) = std::abs(gap) <= step(j) * (1 + 1e-9) ? target(j) : output_(j) + std::copysign(step(j), gap);
  }
  return output_;
}

std::string to_string(ActuatorSafety::State s) {
  switch (s) {
    case ActuatorSafety::State::waiting: return "waiting";
    case ActuatorSafety::State::driving: return "driving";
    case ActuatorSafety::State::stale: return "stale";
    case ActuatorSafety::State::estop: return "estop";
  }
  return "?";
}

}  // namespace coop::policy
