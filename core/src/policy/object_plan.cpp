#include "coop/policy/object_plan.hpp"

#include <algorithm>

#include "coop/core/names.hpp"

namespace coop::policy {

ObjectPlan ObjectPlan::shifted(int by) const {
  ObjectPlan p;
  p.agent_id = agent_id;
  p.priority_rank = priority_rank;
  const int n = static_cast<int>(object_poses.size());
  for (int k = 0; k < n; ++k) {
    const int from = std::clamp(k + by, 0, n - 1);  // the last pose held past the plan's end (by >= 0)
    p.object_poses.push_back(object_poses[from]);
    p.base_poses.push_back(base_poses[from]);
    if (!object_velocities.empty()) p.object_velocities.push_back(object_velocities[from]);
  }
  return p;
}

std::string to_string(PlanSource s) {
  switch (s) {
    case PlanSource::solved: return "solved";
    case PlanSource::fallback: return "fallback";
    case PlanSource::stopped: return "stopped";
    case PlanSource::recovering: return "recovering";
  }
  return "?";
}

std::optional<PlanSource> parse_plan_source(const std::string& text) {
  return parse_name(text, {PlanSource::solved, PlanSource::fallback, PlanSource::stopped, PlanSource::recovering});
}

}  // namespace coop::policy
