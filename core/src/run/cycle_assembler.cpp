#include "coop/run/cycle_assembler.hpp"

#include <algorithm>

namespace coop::run {

CycleAssembler::CycleAssembler(int agents, int controllers, int steps, bool dynamic)
    : agents_(static_cast<std::size_t>(agents)), controllers_(static_cast<std::size_t>(controllers)), dynamic_(dynamic), steps_(steps) {}

void CycleAssembler::state(std::uint32_t cycle, std::size_t agent, const Eigen::VectorXd& q,
                           const Eigen::VectorXd& applied_before, double stamp_s) {
  if (static_cast<int>(cycle) < next_) return;  // recorded already
  Cycle& c = cycles_[cycle];
  c.q[agent] = q;
  if (applied_before.size() == q.size()) c.applied_before[agent] = applied_before;
  c.states_stamp_s = stamp_s;
}

void CycleAssembler::command(std::uint32_t cycle, std::size_t agent, double t_s) {
  if (static_cast<int>(cycle) < next_) return;
  Cycle& c = cycles_[cycle];
  c.commands[agent] = t_s;
  c.last_command_s = t_s;
}

void CycleAssembler::plant(std::uint32_t cycle, std::vector<Eigen::VectorXd> applied_before, DynamicSample sample) {
  if (static_cast<int>(cycle) < next_) return;
  Cycle& c = cycles_[cycle];
  c.plant = std::move(sample);
  c.plant_applied_before = std::move(applied_before);
}

void CycleAssembler::plan(std::uint32_t cycle, const SolveSample& solve) {
  if (static_cast<int>(cycle) < next_) return;
  cycles_[cycle].solves[solve.name] = solve;
}

std::optional<CycleAssembler::Record> CycleAssembler::next() {
  if (done()) return std::nullopt;
  const auto it = cycles_.find(static_cast<std::uint32_t>(next_));
  if (it == cycles_.end() || it->second.q.size() < agents_) return std::nullopt;  // rule 1
  Cycle& c = it->second;
  if (dynamic_ && !c.plant) return std::nullopt;  // rule 6
  Record r;
  r.cycle = next_;
  for (const auto& [agent, q] : c.q) r.q.push_back(q);
  if (next_ < steps_) {  // rule 2
    const auto later = cycles_.find(static_cast<std::uint32_t>(next_ + 1));
    if (later == cycles_.end()) return std::nullopt;
    const auto& applied = dynamic_ ? later->second.plant_applied_before : std::vector<Eigen::VectorXd>();
    if (dynamic_ ? applied.size() < agents_ : later->second.applied_before.size() < agents_) return std::nullopt;
    const auto two_on = cycles_.find(static_cast<std::uint32_t>(next_ + 2));
    const bool plans_in = c.solves.size() >= controllers_;
    const bool plant_two_on = two_on != cycles_.end() && two_on->second.q.size() >= agents_;
    if (!plans_in && !all_ended_ && !plant_two_on) return std::nullopt;
    if (dynamic_)
      r.rates = applied;
    else
      for (const auto& [agent, rate] : later->second.applied_before) r.rates.push_back(rate);
    for (auto& [name, s] : c.solves) r.solves.push_back(std::move(s));
    // rule 4
    r.cycle_ms = 1e3 * ((c.commands.size() >= agents_ ? c.last_command_s : later->second.states_stamp_s) - c.states_stamp_s);
  }
  r.dynamics = std::move(c.plant);
  cycles_.erase(it);
  ++next_;
  return r;
}

}  // namespace coop::run
