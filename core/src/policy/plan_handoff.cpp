#include "coop/policy/plan_handoff.hpp"

#include <algorithm>

#include "coop/core/names.hpp"

namespace coop::policy {

PlanHandoff::PlanHandoff(std::vector<int> awaited_agent_ids, Settings settings)
    : awaited_(std::move(awaited_agent_ids)), settings_(settings) {}

bool PlanHandoff::state_arrived(std::uint32_t cycle, double t) {
  if (static_cast<long>(cycle) <= last_answered_) return false;
  pending_ = cycle;
  waiting_since_ = t;
  return true;
}

void PlanHandoff::plan_arrived(std::uint32_t cycle, const ObjectPlan& plan) {
  if (std::find(awaited_.begin(), awaited_.end(), plan.agent_id) == awaited_.end()) return;
  auto& plans = received_[plan.agent_id];
  plans[cycle] = plan;
  // bounded: decide() drops the ones older than the one it used; this caps plans of cycles still to come
  constexpr std::size_t kMostKept = 64;
  while (plans.size() > kMostKept) plans.erase(plans.begin());
}

const std::pair<const std::uint32_t, ObjectPlan>* PlanHandoff::usable(int id, std::uint32_t k) const {
  const auto agent = received_.find(id);
  if (agent == received_.end()) return nullptr;
  auto it = agent->second.upper_bound(k);
  if (it == agent->second.begin()) return nullptr;
  return &*std::prev(it);
}

PlanHandoff::Decision PlanHandoff::decide(double t) {
  Decision d;
  if (!pending_) return d;
  const std::uint32_t k = *pending_;
  d.cycle = k;
  bool all_current = true, have_all = true;
  for (int id : awaited_) {
    const auto* plan = usable(id, k);
    have_all = have_all && plan;
    all_current = all_current && plan && plan->first == k;
  }
  const double wait_s = have_all ? settings_.plan_wait_s : settings_.startup_wait_s;
  if (!all_current && !(t - waiting_since_ > wait_s)) return d;  // still waiting

  bool too_old = false, missing = false;
  for (int id : awaited_) {
    const auto* plan = usable(id, k);
    const long age = static_cast<long>(k) - (plan ? static_cast<long>(plan->first) : -1L);  // >= 0
    if (age >= settings_.horizon) {
      too_old = true;
      d.why = "the plan of " + participant_name(id) + " is " + (plan ? "older" : "missing") + " than the horizon at cycle " +
              std::to_string(k);
    } else if (plan) {
      d.plans[id] = plan->second.shifted(static_cast<int>(age));
    } else {
      missing = true;
    }
    if (plan) {  // the older ones are of no more use
      auto& plans = received_[id];
      plans.erase(plans.begin(), plans.find(plan->first));
    }
  }
  if (!all_current) ++late_;
  pending_.reset();
  last_answered_ = k;
  if (too_old) {
    d.verdict = Verdict::stop;
  } else if (missing) {
    d.verdict = Verdict::hold_still;
    d.why = "no plan yet from the agents it follows at cycle " + std::to_string(k);
  } else {
    d.verdict = all_current ? Verdict::solve : Verdict::solve_late;
  }
  return d;
}

}  // namespace coop::policy
