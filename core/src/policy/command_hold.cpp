#include "coop/policy/command_hold.hpp"

#include <string>

#include "coop/core/error.hpp"

namespace coop::policy {

namespace {
constexpr double kNever = std::numeric_limits<double>::infinity();
// pieces shorter than this are not driven (the time still moves on): the plant's integrator is not asked for
// steps at rounding level
constexpr double kShortestPieceS = 1e-9;
}  // namespace

CommandHold::CommandHold(const std::vector<int>& dofs, int watchdog_periods) : watchdog_periods_(watchdog_periods) {
  if (watchdog_periods < 2) throw Error("CommandHold: the watchdog needs at least 2 periods, got " + std::to_string(watchdog_periods));
  for (int n : dofs) {
    rates_.push_back(Eigen::VectorXd::Zero(n));
    until_.push_back(kNever);
    last_cycle_.push_back(0);
    holding_.push_back(false);
  }
}

void CommandHold::start(double t) { now_ = t; }

bool CommandHold::moving(std::size_t robot) const {
  // a held zero rate is at rest already; with a stop input (accelerations) any held command moves the robot
  return holding_.at(robot) && (stop_input || rates_.at(robot).squaredNorm() > 0);
}

double CommandHold::expires_at(std::size_t robot) const { return moving(robot) ? until_.at(robot) : kNever; }

void CommandHold::release(std::size_t robot) {
  holding_[robot] = false;
  rates_[robot].setZero();
}

void CommandHold::drive_to(double t, const Advance& advance) {
  if (t > now_ + kShortestPieceS) {
    if (stop_input)
      for (std::size_t i = 0; i < rates_.size(); ++i)
        if (!holding_[i]) rates_[i] = stop_input(i);
    advance(rates_, t - now_);
  }
  now_ = std::max(now_, t);
}

void CommandHold::expire_until(double t, const Advance& advance) {
  for (;;) {  // the earliest expiry first: each piece is driven with what was in effect over it
    std::size_t first = rates_.size();
    for (std::size_t i = 0; i < rates_.size(); ++i)
      if (expires_at(i) <= t && (first == rates_.size() || until_[i] < until_[first])) first = i;
    if (first == rates_.size()) return;
    drive_to(until_[first], advance);
    release(first);
    ++expired_;
    if (on_expired) on_expired(first, until_[first]);
  }
}

void CommandHold::advance_to(double t, const Advance& advance) {
  expire_until(t, advance);
  drive_to(t, advance);
}

void CommandHold::accept(std::size_t robot, const Eigen::VectorXd& rates, std::uint32_t cycle, double t, double expiry_s,
                         const Advance& advance) {
  if (rates.size() != rates_.at(robot).size())
    throw Error("CommandHold: robot " + std::to_string(robot) + " has " + std::to_string(rates_[robot].size()) +
                " joints, its command " + std::to_string(rates.size()));
  advance_to(t, advance);
  rates_[robot] = rates;
  holding_[robot] = true;
  until_[robot] = t + expiry_s;
  last_cycle_[robot] = cycle;
}

std::vector<std::size_t> CommandHold::watchdog(std::uint32_t cycle, std::optional<std::size_t> deadline_named) {
  std::vector<std::size_t> stopped;
  for (std::size_t i = 0; i < rates_.size(); ++i) {
    const long unanswered = static_cast<long>(cycle) - static_cast<long>(last_cycle_[i]);
    const bool deadline = deadline_named && *deadline_named == i && unanswered > 0;
    if ((deadline || unanswered >= watchdog_periods_ - 1) && moving(i)) {
      release(i);
      stopped.push_back(i);
    }
  }
  return stopped;
}

}  // namespace coop::policy
